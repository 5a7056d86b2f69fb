"""The MGCN's mesh pyramid and Chebyshev convolutions, its training, and the identity constraints."""

from collections import deque

import numpy as np
import torch

from gdp_train import losses
from gdp_train.corpus.rig import load_mediapipe
from gdp_train.mesh_hierarchy import build_hierarchy, down_matrix, scaled_laplacian, up_matrix
from gdp_train.mgcn import ChebConv, load_mgcn, train_mgcn


def connected(edges: np.ndarray, n: int) -> bool:
    neighbours = [[] for _ in range(n)]
    for a, b in edges:
        neighbours[a].append(b)
        neighbours[b].append(a)
    seen, todo = {0}, deque([0])
    while todo:
        for u in neighbours[todo.popleft()]:
            if u not in seen:
                seen.add(u)
                todo.append(u)
    return len(seen) == n


def test_pyramid_of_the_mediapipe_face_is_connected_and_interpolates():
    rig = load_mediapipe()
    edges, steps = build_hierarchy(rig.neutral, rig.triangles, levels=3, factor=4)
    sizes = [rig.num_vertices] + [len(s.kept) for s in steps]
    assert sizes == [468, 117, 29, 7]
    for e, n in zip(edges, sizes):
        assert connected(e, n), f"level with {n} vertices falls apart"
    for step, n in zip(steps, sizes):
        down, up = down_matrix(step).to_dense(), up_matrix(step).to_dense()
        assert torch.allclose(down.sum(dim=1), torch.ones(len(step.kept)))
        assert torch.allclose(up.sum(dim=1), torch.ones(n))
        # A kept vertex's own value survives down- then up-sampling of a smooth field only approximately,
        # but the kept vertex itself is copied exactly when up-sampling.
        assert torch.allclose(up[step.kept], torch.eye(len(step.kept)))
    # A linear field (the height) survives one down/up round trip closely: the operators are local.
    y = torch.from_numpy(rig.neutral[:, 1:2]).float()
    round_trip = up_matrix(steps[0]) @ (down_matrix(steps[0]) @ y)
    assert float((round_trip - y).abs().mean()) < 0.1 * float((y - y.mean()).abs().mean())


def test_chebyshev_convolution_matches_the_dense_recurrence():
    rig = load_mediapipe()
    edges, _ = build_hierarchy(rig.neutral, rig.triangles, levels=1)
    lap = scaled_laplacian(edges[0], rig.num_vertices)
    dense = lap.to_dense()
    eig = torch.linalg.eigvalsh(dense.double())
    assert float(eig.abs().max()) <= 1.0 + 1e-6  # scaled spectrum in [-1, 1]
    torch.manual_seed(0)
    conv = ChebConv(3, 5, order=4)
    x = torch.randn(rig.num_vertices, 2, 3)
    t = [x, torch.einsum("ij,jbc->ibc", dense, x)]
    for _ in range(2):
        t.append(2 * torch.einsum("ij,jbc->ibc", dense, t[-1]) - t[-2])
    expected = sum(torch.matmul(tk, conv.weight[k]) for k, tk in enumerate(t)) + conv.bias
    assert torch.allclose(conv(x, lap), expected, atol=1e-5)


def test_mgcn_learns_the_smoke_corpus_and_round_trips(smoke, tmp_path):
    path = tmp_path / "mgcn.pt"
    report = train_mgcn(smoke, path, epochs=4, frame_stride=2, batch=32)
    assert report["pyramid"] == [468, 117, 29, 7]
    assert report["val_mm"] < 0.6 * report["still_val_mm"], report
    model = load_mgcn(path)
    x = torch.from_numpy(np.load(smoke / "S00" / "sequences" / "000" / "verts.npy")[:8])
    x = (x - torch.from_numpy(np.load(smoke / "S00" / "template.npy"))).reshape(8, -1)
    with torch.no_grad():
        code = model.encode(x)
    assert code.shape == (8, 64) and torch.isfinite(code).all()


def test_normalised_hsic_measures_dependence():
    g = torch.Generator().manual_seed(0)
    x = torch.randn(128, 64, generator=g)
    assert abs(float(losses.normalised_hsic(x, x)) - 1.0) < 1e-5
    assert abs(float(losses.normalised_hsic(x, 3.0 * x + 1.0)) - 1.0) < 1e-4  # median bandwidth: scale-free
    independent = float(losses.normalised_hsic(x, torch.randn(128, 64, generator=g)))
    noisy = float(losses.normalised_hsic(x, torch.tanh(x) + 0.5 * torch.randn(128, 64, generator=g)))
    # In 64 dimensions with 128 samples the kernel estimate of independence is far from 0 (~0.45).
    assert independent + 0.2 < noisy < 1.0


def test_hsic_loss_gradient_raises_dependence():
    g = torch.Generator().manual_seed(1)
    target = torch.randn(64, 8, generator=g)
    r = torch.randn(64, 8, generator=g, requires_grad=True)
    opt = torch.optim.Adam([r], lr=0.1)
    before = float(losses.normalised_hsic(r, target).detach())
    for _ in range(50):
        opt.zero_grad()
        losses.hsic(r, target).backward()
        opt.step()
    assert before < 0.3 and float(losses.normalised_hsic(r, target).detach()) > 0.9


def test_huber_is_quadratic_then_linear():
    zero = torch.zeros(1, 1)
    assert float(losses.huber(torch.full((1, 1), 0.5), zero)) == 0.125  # 0.5 * 0.5^2
    assert float(losses.huber(torch.full((1, 1), 3.0), zero)) == 2.5  # xi * (3 - xi / 2)


def test_device_choice():
    from gdp_train.device import pick_device

    assert pick_device("cpu").type == "cpu"
    assert pick_device("auto").type == ("cuda" if torch.cuda.is_available() else "cpu")
    if not torch.cuda.is_available():
        import pytest

        with pytest.raises(ValueError, match="no CUDA device"):
            pick_device("cuda")
