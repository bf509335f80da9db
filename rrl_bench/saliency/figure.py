"""One PNG per frame: the network's input, then Grad-CAM and guided backprop side by side per target."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _unit(x: np.ndarray) -> np.ndarray:
    span = float(x.max() - x.min())
    return (x - x.min()) / span if span > 0 else np.zeros_like(x)


def guided_image(grads: np.ndarray) -> np.ndarray:
    """(3, h, w) gradients -> (h, w, 3) in [0, 1], the usual view: centred, 0.1 per standard deviation."""
    g = grads.transpose(1, 2, 0)
    g = (g - g.mean()) / (g.std() + 1e-12)
    return np.clip(0.5 + 0.1 * g, 0.0, 1.0)


def _mass(value) -> str:
    return "mass -" if value is None else f"mass {value:.2f}"


def write_frame(path: Path, image: np.ndarray, mask: np.ndarray, panels: list[tuple], title: str) -> None:
    """image (h, w, 3) in [0, 1]; mask (h, w) soft object-or-robot mask;
    panels: (label, cam (h, w), gbp (3, h, w), cam's object mass, gbp's object mass)."""
    cols = 2 + 2 * len(panels)
    fig, axes = plt.subplots(1, cols, figsize=(1.9 * cols, 2.2), dpi=100)
    axes[0].imshow(image)
    axes[0].set_title("input", fontsize=7)
    axes[1].imshow(image * (0.25 + 0.75 * mask[..., None]))
    axes[1].set_title(f"object + robot ({mask.mean():.0%})", fontsize=7)
    for k, (label, cam, gbp, cam_mass, gbp_mass) in enumerate(panels):
        ax_cam, ax_gbp = axes[2 + 2 * k], axes[3 + 2 * k]
        ax_cam.imshow(image)
        ax_cam.imshow(_unit(cam), cmap="jet", alpha=0.5, vmin=0, vmax=1)
        ax_cam.set_title(f"Grad-CAM, {_mass(cam_mass)}\n{label}", fontsize=7)
        ax_gbp.imshow(guided_image(gbp))
        ax_gbp.set_title(f"guided backprop, {_mass(gbp_mass)}\n{label}", fontsize=7)
    for ax in axes:
        ax.set_axis_off()
    fig.suptitle(title, fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
