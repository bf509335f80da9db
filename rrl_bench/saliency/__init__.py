"""Attention maps under distractors: Grad-CAM and guided backprop (Captum) over task frames.

    from rrl_bench.saliency import SaliencyConfig, run
    run(SaliencyConfig(task="adroit/door", encoder="efficientnet_lite0",
                       conditions=("clean", "object-color"), out=Path("sal")))

Modules: attribution (Captum wrappers), models (the ImageNet-class target), policy (a trained
DAPG-family run as target), masks (object/robot pixels from MuJoCo segmentation, object
mass), frames (same-seed zero-action frames per condition), figure (PNGs), command (the
config and the command), cli. Sits above tasks, perturb, encoders and algos; the report
reads its JSON and never the other way round.
"""
from rrl_bench.saliency.command import SaliencyConfig, SaliencyError, run

__all__ = ["SaliencyConfig", "SaliencyError", "run"]
