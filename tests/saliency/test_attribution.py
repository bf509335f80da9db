"""Grad-CAM and guided backprop against maps computed by hand with numpy."""
import numpy as np
import pytest
import torch

from rrl_bench.saliency.attribution import GuidedReLU6, grad_cam, guided_backprop, prepare_for_guided_backprop


class OneConv(torch.nn.Module):
    """conv 3x3 (1 -> 2 channels, padding 1) -> ReLU -> global average pool -> linear (2 -> 3)."""

    def __init__(self):
        super().__init__()
        g = torch.Generator().manual_seed(0)
        self.conv = torch.nn.Conv2d(1, 2, 3, padding=1)
        self.fc = torch.nn.Linear(2, 3)
        with torch.no_grad():
            for p in (*self.conv.parameters(), *self.fc.parameters()):
                p.copy_(torch.randn(p.shape, generator=g))

    def forward(self, x):
        return self.fc(torch.relu(self.conv(x)).mean((2, 3)))


def conv_numpy(x, w, b):
    """x (H, W), w (C, 3, 3), b (C,) -> (C, H, W), zero padding 1 (cross-correlation, as torch)."""
    h, wd = x.shape
    xp = np.pad(x, 1)
    out = np.empty((len(w), h, wd))
    for c in range(len(w)):
        for i in range(h):
            for j in range(wd):
                out[c, i, j] = (xp[i:i + 3, j:j + 3] * w[c]).sum() + b[c]
    return out


def test_grad_cam_of_one_conv_layer_matches_the_hand_computed_map():
    model = OneConv().eval()
    x = torch.randn(1, 1, 6, 5, generator=torch.Generator().manual_seed(1))
    k = 2
    cam = grad_cam(model, model.conv, x, k)[0]
    # By hand: A = conv(x); y_k = sum_c W[k, c] mean_ij relu(A_c), so dy_k/dA_c(i, j) = W[k, c] [A_c > 0] / HW;
    # alpha_c = mean_ij of that; Grad-CAM = relu(sum_c alpha_c A_c) at the layer's (= the input's) resolution.
    A = conv_numpy(x[0, 0].numpy(), model.conv.weight[:, 0].detach().numpy(), model.conv.bias.detach().numpy())
    W = model.fc.weight.detach().numpy()
    hw = A.shape[1] * A.shape[2]
    alpha = np.array([(W[k, c] * (A[c] > 0) / hw).mean() for c in range(2)])
    expected = np.maximum((alpha[:, None, None] * A).sum(0), 0)
    assert expected.max() > 0 and (expected == 0).any()  # the ReLU matters in this example
    np.testing.assert_allclose(cam, expected, rtol=1e-5, atol=1e-7)


def test_grad_cam_is_upsampled_to_the_input_size():
    model = torch.nn.Sequential(torch.nn.Conv2d(3, 4, 3, stride=4), torch.nn.ReLU(), torch.nn.Flatten(),
                                torch.nn.LazyLinear(2))
    x = torch.randn(2, 3, 16, 16)
    model(x)
    cam = grad_cam(model, model[0], x, [0, 1])
    assert cam.shape == (2, 16, 16) and (cam >= 0).all()


@pytest.mark.parametrize("act", [torch.nn.ReLU, torch.nn.ReLU6])
def test_guided_backprop_passes_only_positive_gradients_through_active_units(act):
    g = torch.Generator().manual_seed(3)
    model = torch.nn.Sequential(torch.nn.Linear(5, 8), act(), torch.nn.Linear(8, 1)).eval()
    with torch.no_grad():
        model[0].weight.copy_(3 * torch.randn(8, 5, generator=g))
        model[0].bias.copy_(torch.randn(8, generator=g))
        model[2].weight.copy_(torch.randn(1, 8, generator=g))
    x = torch.randn(1, 5, generator=g)
    prepare_for_guided_backprop(model)
    got = guided_backprop(model, x, 0)[0]
    # By hand: z = W1 x + b1; the unit passes gradient where the activation is increasing (0 < z, and z < 6 for
    # ReLU6); guided backprop then keeps only the positive part: dx = W1^T (relu(w2) * active).
    W1, b1, w2 = (t.detach().numpy().astype(np.float64) for t in (model[0].weight, model[0].bias, model[2].weight[0]))
    z = W1 @ x[0].numpy() + b1
    active = (z > 0) & ((z < 6) if act is torch.nn.ReLU6 else True)
    expected = W1.T @ (np.maximum(w2, 0) * active)
    plain = W1.T @ (w2 * active)
    assert not np.allclose(expected, plain)  # the example tells guided from plain gradients
    if act is torch.nn.ReLU6:
        assert (z > 6).any()  # and exercises the clip at 6
    np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-6)


def test_relu6_swap_keeps_the_forward():
    model = torch.nn.Sequential(torch.nn.Linear(4, 4), torch.nn.ReLU6(inplace=True))
    x = 10 * torch.randn(3, 4)
    before = model(x)
    prepare_for_guided_backprop(model)
    assert isinstance(model[1], GuidedReLU6) and torch.equal(model(x), before)
