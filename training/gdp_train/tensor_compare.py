"""Compare regenerated tensors with committed ones across machines.

Golden files are written on one CPU and regenerated on another: PyTorch/oneDNN and numpy choose
kernels (AVX2, AVX-512, AMX) at run time and sum in different orders, so float results agree only
to rounding. Names, shapes, dtypes and integer data must match exactly; floating-point data within `atol + rtol * |committed|`
(numpy's allclose rule), which rounding noise passes (about 1e-7 relative in float32) and a real
change (a retrained weight, a changed formula) fails.
"""

from collections.abc import Mapping

import numpy as np

RTOL = 1e-5
ATOL = 1e-6


def _as_numpy(t) -> np.ndarray:
    """A numpy array of a numpy array or a torch tensor (bf16/f16 widened to f32)."""
    if isinstance(t, np.ndarray):
        return t
    import torch

    if t.dtype in (torch.bfloat16, torch.float16):
        return t.float().numpy()
    return t.numpy()


def _dtype_name(t) -> str:
    return str(t.dtype).removeprefix("torch.")


def tensor_mismatch(name: str, fresh, committed, rtol: float = RTOL, atol: float = ATOL) -> str | None:
    """Why `fresh` differs from `committed` beyond float rounding, or None when it does not."""
    if _dtype_name(fresh) != _dtype_name(committed):
        return f"{name}: dtype {_dtype_name(fresh)} != committed {_dtype_name(committed)}"
    a, b = _as_numpy(fresh), _as_numpy(committed)
    if a.shape != b.shape:
        return f"{name}: shape {a.shape} != committed {b.shape}"
    if a.size == 0:
        return None
    if not np.issubdtype(b.dtype, np.floating):
        if np.array_equal(a, b):
            return None
        at = np.unravel_index(np.argmax(a != b), a.shape)
        return f"{name}: integer data differs, first at {tuple(int(i) for i in at)}: {a[at]} != {b[at]}"
    a64, b64 = a.astype(np.float64), b.astype(np.float64)
    if not np.array_equal(np.isnan(a64), np.isnan(b64)):
        return f"{name}: NaNs in different places"
    a64, b64 = np.nan_to_num(a64, nan=0.0), np.nan_to_num(b64, nan=0.0)
    scale = float(np.abs(b64).max())
    diff = np.abs(a64 - b64)
    allowed = atol + rtol * np.abs(b64)
    if np.all(diff <= allowed):
        return None
    at = np.unravel_index(np.argmax(diff - allowed), a.shape)
    return (
        f"{name}: largest difference {diff.max():.3g} (allowed {allowed[at]:.3g} at {tuple(int(i) for i in at)}: "
        f"{a64[at]:.9g} vs committed {b64[at]:.9g}; tensor scale {scale:.3g})"
    )


def assert_tensors_match(
    fresh: Mapping, committed: Mapping, what: str, rerun: str, tolerances: Mapping[str, dict] | None = None
) -> None:
    """Assert two name → tensor maps hold the same names, and tensors equal up to float rounding.

    `what` names the file in the message, `rerun` the command that refreshes it; `tolerances` maps a
    tensor name to its own `rtol`/`atol` where another library's kernels make it looser."""
    tolerances = tolerances or {}
    assert fresh.keys() == committed.keys(), (
        f"{what}: tensor names changed (fresh {sorted(fresh)} vs committed {sorted(committed)}); rerun {rerun}"
    )
    problems = [p for k in fresh if (p := tensor_mismatch(k, fresh[k], committed[k], **tolerances.get(k, {})))]
    assert not problems, f"{what} is stale; rerun {rerun}:\n  " + "\n  ".join(problems)
