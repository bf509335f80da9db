"""SAC-family building blocks: random crops, frame-index replay buffer, CURL warm-up."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium import spaces

from rrl_bench.algos.sac.buffer import FrameReplayBuffer, random_crop
from rrl_bench.algos.sac.encoder import ConvEncoder, contrastive_warmup
from rrl_bench.algos.sac.obs import ObservationView

K = 3


def test_random_crop_differs_per_sample_and_keeps_shape():
    # one 20x20 image whose pixels are all distinct, repeated: any difference between crops is the offset
    base = np.arange(6 * 20 * 20, dtype=np.int64).reshape(6, 20, 20) % 251
    x = np.repeat(base[None].astype(np.uint8), 64, axis=0)
    out = random_crop(x, 16, np.random.default_rng(0))
    assert out.shape == (64, 6, 16, 16) and out.dtype == np.uint8
    offsets = set()
    for crop in out:
        # every crop is a window of the source, with one offset shared by all channels
        hits = [(t, l) for t in range(5) for l in range(5) if np.array_equal(crop, base[:, t:t + 16, l:l + 16])]
        assert len(hits) == 1
        offsets.add(hits[0])
    assert len(offsets) > 10  # 25 possible offsets, 64 draws


def _pixel_space(size=8, cams=1):
    return spaces.Dict({"pixels": spaces.Box(0, 255, (K * cams * 3, size, size), np.uint8),
                        "proprio": spaces.Box(-np.inf, np.inf, (2,), np.float32)})


def _raw_space(size=8, cams=1):
    return spaces.Dict({"pixels": spaces.Box(0, 255, (cams, size, size, 3), np.uint8),
                        "proprio": spaces.Box(-np.inf, np.inf, (2,), np.float32),
                        "state": spaces.Box(-np.inf, np.inf, (3,), np.float64)})


def _frame(ep: int, t: int, size=8) -> dict:
    """A raw observation whose frame encodes (episode, time) in every pixel."""
    px = np.full((1, 1, size, size, 3), 0, np.uint8)
    px[..., 0], px[..., 1] = ep, t
    return {"pixels": px, "proprio": np.array([[ep, t]], np.float32), "state": np.zeros((1, 3))}


def _fill(buffer: FrameReplayBuffer, lengths: list[int]) -> list[tuple[dict, dict]]:
    """Play episodes through the real ObservationView and SB3's add() convention; returns what was added."""
    view = ObservationView(("pixels", "proprio"), _raw_space(), K, 8)
    added = []
    for ep, T in enumerate(lengths):
        view.reset()
        obs = view.observe(_frame(ep, 0))
        for t in range(1, T + 1):
            nxt = view.observe(_frame(ep, t))
            done = t == T
            buffer.add(obs, nxt, np.zeros((1, 1), np.float32), np.array([t], np.float32), np.array([done]),
                       [{"TimeLimit.truncated": done}])
            added.append(({k: v[0].copy() for k, v in obs.items()}, {k: v[0].copy() for k, v in nxt.items()}))
            obs = nxt
    return added


def _check_all(buffer: FrameReplayBuffer, added: list) -> None:
    n = buffer.size()
    # the buffer holds the last n transitions, oldest first from `pos` when it has wrapped
    order = [(buffer.pos + i) % n for i in range(n)] if buffer.full else list(range(n))
    for (obs, nxt), row in zip(added[-n:], order):
        got_obs = buffer.gather(buffer.obs_frames[row:row + 1])[0]
        got_next = buffer.gather(buffer.next_frames[row:row + 1])[0]
        assert np.array_equal(got_obs, obs["pixels"]) and np.array_equal(got_next, nxt["pixels"])
        assert np.array_equal(buffer.vectors["proprio"][row], obs["proprio"])
        assert np.array_equal(buffer.next_vectors["proprio"][row], nxt["proprio"])


def test_frame_stack_indices_across_episode_boundaries():
    buffer = FrameReplayBuffer(100, _pixel_space(), spaces.Box(-1, 1, (1,)), device="cpu", stack_key="pixels",
                               frame_stack=K, crop_size=None, min_episode_length=4)
    added = _fill(buffer, [5, 4, 6])
    assert buffer.size() == 15
    _check_all(buffer, added)
    # the first stack of an episode is its first frame three times, never the last episode's frames
    first_of_second = buffer.gather(buffer.obs_frames[5:6])[0].reshape(K, 3, 8, 8)
    assert (first_of_second[:, 0] == 1).all() and (first_of_second[:, 1] == 0).all()
    # frames are stored once: one per step plus one per episode start, not 2k per transition
    assert buffer.frames_written == 15 + 3
    # time limits are not terminations: every transition bootstraps
    assert not buffer.dones[:15].any()


def test_frame_stack_indices_after_wraparound():
    buffer = FrameReplayBuffer(8, _pixel_space(), spaces.Box(-1, 1, (1,)), device="cpu", stack_key="pixels",
                               frame_stack=K, crop_size=None, min_episode_length=3)
    added = _fill(buffer, [4, 3, 5, 3, 4])  # 19 transitions through an 8-transition buffer
    assert buffer.full and buffer.size() == 8
    _check_all(buffer, added)
    samples = buffer.sample(32)  # reading only live frames: the overwrite check must not fire
    assert samples.observations["pixels"].shape == (32, K * 3, 8, 8)


def test_sampled_pixels_are_cropped_and_next_obs_follow():
    buffer = FrameReplayBuffer(50, _pixel_space(), spaces.Box(-1, 1, (1,)), device="cpu", stack_key="pixels",
                               frame_stack=K, crop_size=6, min_episode_length=4, seed=1)
    _fill(buffer, [6, 6])
    s = buffer.sample(16)
    assert s.observations["pixels"].shape == (16, K * 3, 6, 6) and s.observations["pixels"].dtype == torch.uint8
    # frames encode (episode, t): the newest frame of next_obs is one step after that of obs
    t_obs = s.observations["pixels"][:, -2, 0, 0].long()  # green channel of the newest frame
    t_next = s.next_observations["pixels"][:, -2, 0, 0].long()
    assert torch.equal(t_next, t_obs + 1)
    assert torch.equal(s.rewards[:, 0].long(), t_next)  # reward t was stored with the step into frame t


def test_buffer_save_load_roundtrip(tmp_path):
    kwargs = dict(device="cpu", stack_key="pixels", frame_stack=K, crop_size=6, min_episode_length=4, seed=3)
    a = FrameReplayBuffer(12, _pixel_space(), spaces.Box(-1, 1, (1,)), **kwargs)
    _fill(a, [5, 6, 4])
    a.save(tmp_path / "buf")
    b = FrameReplayBuffer(12, _pixel_space(), spaces.Box(-1, 1, (1,)), **kwargs)
    b.load(tmp_path / "buf")
    sa, sb = a.sample(8), b.sample(8)  # same data and the same sampling stream
    assert torch.equal(sa.observations["pixels"], sb.observations["pixels"])
    assert torch.equal(sa.next_observations["proprio"], sb.next_observations["proprio"])
    with pytest.raises(ValueError, match="capacity"):
        FrameReplayBuffer(13, _pixel_space(), spaces.Box(-1, 1, (1,)), **kwargs).load(tmp_path / "buf")


def test_feature_stacks_and_state_vectors():
    # SAC+RRL stores float feature vectors as the stacked items; State SAC stores vectors only
    space = spaces.Dict({"features": spaces.Box(-np.inf, np.inf, (K * 4,), np.float32)})
    buf = FrameReplayBuffer(20, space, spaces.Box(-1, 1, (1,)), device="cpu", stack_key="features", frame_stack=K)
    for t in range(5):
        obs = {"features": np.concatenate([np.full(4, max(0, t - j), np.float32) for j in (2, 1, 0)])[None]}
        nxt = {"features": np.concatenate([np.full(4, max(0, t + 1 - j), np.float32) for j in (2, 1, 0)])[None]}
        buf.add(obs, nxt, np.zeros((1, 1)), np.zeros(1), np.array([t == 4]), [{"TimeLimit.truncated": t == 4}])
        assert np.array_equal(buf.gather(buf.obs_frames[t:t + 1])[0], obs["features"][0])
    state_buf = FrameReplayBuffer(20, spaces.Dict({"state": spaces.Box(-1, 1, (3,))}), spaces.Box(-1, 1, (1,)),
                                  device="cpu")
    state_buf.add({"state": np.ones((1, 3))}, {"state": np.zeros((1, 3))}, np.zeros((1, 1)), np.ones(1),
                  np.array([True]), [{}])  # a true termination (no time limit) is stored as done
    s = state_buf.sample(4)
    assert s.dones.min() == 1 and s.observations["state"].shape == (4, 3)


def test_memory_one_frame_per_transition():
    # 100k transitions of 84 px RGB, stack 3, episodes of >= 100 steps: ~1 frame per transition
    space = spaces.Dict({"pixels": spaces.Box(0, 255, (K * 3, 84, 84), np.uint8)})
    buf = FrameReplayBuffer(100_000, space, spaces.Box(-1, 1, (1,)), device="cpu", stack_key="pixels",
                            frame_stack=K, min_episode_length=100)
    frame_bytes = 3 * 84 * 84
    assert buf.frames.nbytes < 1.04 * 100_000 * frame_bytes  # vs 2 * 3 = 6 frames per transition as copies


def _shapes_dataset(n: int, size: int, seed: int = 0) -> np.ndarray:
    """n distinct images: a coloured square at a random place on a dark background."""
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 3, size, size), np.uint8)
    for i in range(n):
        top, left = rng.integers(0, size - 8, 2)
        x[i, :, top:top + 8, left:left + 8] = rng.integers(60, 256, 3)[:, None, None]
    return x


def test_contrastive_loss_falls_on_tiny_images():
    torch.manual_seed(0)
    images = _shapes_dataset(48, 24)
    space = spaces.Dict({"pixels": spaces.Box(0, 255, (3, 24, 24), np.uint8)})
    buf = FrameReplayBuffer(64, space, spaces.Box(-1, 1, (1,)), device="cpu", stack_key="pixels", frame_stack=1,
                            crop_size=20, seed=0)
    buf.add_episode(images, {}, np.zeros((47, 1), np.float32), np.zeros(47, np.float32))
    encoder, key = ConvEncoder(3, 20, feature_dim=16, n_filters=8, n_layers=2), ConvEncoder(3, 20, 16, 8, 2)
    key.load_state_dict(encoder.state_dict())
    key_before = key.head[0].weight.detach().clone()
    losses = contrastive_warmup(encoder, key, buf.sample_pairs, steps=80, batch_size=32, lr=1e-3)
    first, last = np.mean(losses[:10]), np.mean(losses[-10:])
    assert first > 3.0  # about log(32) = 3.47 or more: anchors cannot yet tell their positive from the batch
    assert last < 2.8 and last < 0.75 * first, (first, last)
    # the key encoder followed the online one (EMA), it did not stay at its start
    assert not torch.equal(key.head[0].weight, key_before)
