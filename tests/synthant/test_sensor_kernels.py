"""The arena's compiled sensors give the bits of the numpy sensors they replace, and of their
own uncompiled source (``py_func``), so the model is the same with and without numba."""

import math
import subprocess
import sys
import textwrap
from fractions import Fraction

import numpy as np
import pytest
from synthant.arena import Arena, ArenaParams
from synthant.arena.sensing import PORTS, CompiledSensing, NumpySensing
from synthant.sensors import kernels as K
from synthant.sensors.fused import GEMM_FUSES, GEMV_FUSES, dot2, fma

from neurosim.modules import ModuleContext
from neurosim.plugin import HAVE_NUMBA

compiled = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")

CASES = {
    "A": {"arena": {"kind": "A"}},
    "C": {"arena": {"kind": "C"}},
    "C, camera range 0.5 m": {"arena": {"kind": "C"}, "camera": {"max_range": 0.5}},
    "C, 90 deg camera, 4 rays": {"arena": {"kind": "C"}, "proximity": {
        "angles_deg": [0, 90, 180, 270]}, "camera": {"fov_deg": 90, "pixels": 45}},
}


def _arena(params: dict) -> Arena:
    ctx = ModuleContext(name="arena", dt=1 / 30, rng=np.random.default_rng(0))
    return Arena(ArenaParams(**params), ctx)


def _sensings(arena: Arena, present: np.ndarray) -> list[NumpySensing]:
    lay = arena.layout
    out = []
    for cls in (NumpySensing, CompiledSensing):
        s = cls(arena.params, lay)
        idx = np.flatnonzero(present)
        s.set_landmarks(arena.landmarks.positions[idx].copy(), lay.radii[idx].copy(),
                        lay.hues[idx] / (2 * math.pi), idx, len(lay.names))
        out.append(s)
    return out


def _poses(arena: Arena, present: np.ndarray, n: int, seed: int):
    """Poses anywhere in the arena, as many close to a landmark (proximity, occlusion) and as
    many near an obstacle's corner, on one of its edges or on an edge's line (grazing rays)."""
    rng = np.random.default_rng(seed)
    lay = arena.layout
    centres = arena.landmarks.positions[present]
    for i in range(3 * n):
        if i % 3 == 1 and len(centres):
            x, y = centres[rng.integers(len(centres))] + rng.uniform(-0.15, 0.15, 2)
        elif i % 3 == 2 and lay.obstacles:
            poly = lay.obstacles[rng.integers(len(lay.obstacles))]
            k = rng.integers(len(poly))
            a, b = poly[k], poly[(k + 1) % len(poly)]
            u = rng.random()
            if u < 0.3:  # on the edge's line, beyond its ends
                x, y = a + (b - a) * rng.choice([-1.0, 1.0]) * rng.uniform(1.01, 3.0)
            elif u < 0.6:  # on the edge (touching the obstacle)
                x, y = a + (b - a) * rng.uniform(0.01, 0.99)
            else:
                x, y = a + rng.uniform(-0.1, 0.1, 2)
            x, y = min(max(x, 0.02), lay.width - 0.02), min(max(y, 0.02), lay.height - 0.02)
        else:
            x, y = rng.uniform(0.02, lay.width - 0.02), rng.uniform(0.02, lay.height - 0.02)
        th = float(rng.uniform(-20.0, 20.0))  # unwrapped, as the physics leaves it
        x0, y0, th0 = x - 0.005 * rng.normal(), y - 0.005 * rng.normal(), th - 0.05 * rng.normal()
        noise = rng.standard_normal(arena._noise_cols) * (3.0 if i % 2 else 1.0)
        yield float(x0), float(y0), th0, float(x), float(y), th, noise


def _read(sensing: NumpySensing, arena: Arena, pose) -> list[np.ndarray]:
    ports = tuple(np.full(arena.outputs[k].size, -7.0) for k in PORTS)
    at = np.full(3, -7.0)
    sensing.sense(*pose, ports, at)
    return [*ports, at]


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def _present_sets(arena: Arena):
    n = len(arena.layout.names)
    yield "all", np.ones(n, bool)
    yield "two removed", np.arange(n) >= 2
    yield "one", np.arange(n) == n - 1
    yield "none", np.zeros(n, bool)


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_sensing_is_the_numpy_sensing_bit_for_bit(case):
    arena = _arena(CASES[case])
    for k, (which, present) in enumerate(_present_sets(arena)):
        reference, fast = _sensings(arena, present)
        for pose in _poses(arena, present, 100, seed=k):
            for name, want, got in zip(PORTS + ("pose",), _read(reference, arena, pose),
                                       _read(fast, arena, pose), strict=True):
                assert _same(got, want), (case, which, name, pose[3:6])


@compiled
def test_the_sense_kernel_is_its_source(monkeypatch):
    # the kernel and every kernel it calls as plain Python (fma by exact rationals)
    arena = _arena(CASES["C"])
    present = np.arange(len(arena.layout.names)) != 3
    _, fast = _sensings(arena, present)
    poses = list(_poses(arena, present, 3, seed=9))
    want = [_read(fast, arena, p) for p in poses]
    for mod in (K, sys.modules[dot2.__module__]):
        for name, obj in list(vars(mod).items()):
            if hasattr(obj, "py_func"):
                monkeypatch.setattr(mod, name, obj.py_func)
    assert not hasattr(K.sense, "py_func")
    for p, w in zip(poses, want, strict=True):
        for name, a, b in zip(PORTS + ("pose",), _read(fast, arena, p), w, strict=True):
            assert _same(a, b), name


@pytest.mark.parametrize("n", [0, 1, 7, 8, 9, 24, 31, 128, 129, 200, 1000, 1037])
def test_pairwise_sum_adds_in_numpys_order(n):
    rng = np.random.default_rng(n)
    a = rng.normal(size=n) * 10.0 ** rng.integers(-8, 8, size=n)
    want = a.sum()
    assert K.pairwise_sum(a, 0, n) == want
    if HAVE_NUMBA:
        assert K.pairwise_sum.py_func(a, 0, n) == want


def test_fma_rounds_once():
    rng = np.random.default_rng(1)
    for a, b, c in rng.normal(size=(200, 3)):
        exact = float(Fraction(a) * Fraction(b) + Fraction(c))
        assert fma(a, b, c) == exact
        if HAVE_NUMBA:
            assert dot2(c, 1.0, a, b, True) == exact
    assert math.isnan(fma(math.inf, 0.0, 1.0)) and fma(1.0, 2.0, -math.inf) == -math.inf


@pytest.mark.parametrize("rows", [1, 2, 3, 8, 12])
def test_dot2_rounds_as_numpys_matmul(rows):
    rng = np.random.default_rng(rows)
    a = rng.normal(size=(rows, 2))
    b = rng.normal(size=(2, 188))
    fused = GEMM_FUSES if rows > 1 else GEMV_FUSES
    want = a @ b
    got = np.array([[dot2(a[i, 0], b[0, j], a[i, 1], b[1, j], fused) for j in range(188)]
                    for i in range(rows)])
    assert _same(got, want)


def test_without_numba_the_arena_senses_with_numpy_and_the_kernels_run_as_python():
    script = textwrap.dedent("""
        import sys
        sys.modules["numba"] = None  # as if numba were not installed
        import numpy as np
        from neurosim.plugin import HAVE_NUMBA
        from synthant.arena import Arena, ArenaParams
        from synthant.arena.sensing import PORTS, CompiledSensing, NumpySensing
        from neurosim.modules import ModuleContext
        assert not HAVE_NUMBA
        ctx = ModuleContext(name="arena", dt=1 / 30, rng=np.random.default_rng(0))
        arena = Arena(ArenaParams(arena={"kind": "C"}), ctx)
        assert type(arena._sensing) is NumpySensing
        outputs = {k: np.zeros(p.size) for k, p in arena.outputs.items()}
        arena.init(outputs)
        for _ in range(5):
            arena.step({"motor": np.array([1.0, 0.0, 0.3, 0.0])}, outputs)
        fast = CompiledSensing(arena.params, arena.layout)
        s = arena._sensing
        fast.set_landmarks(s._centres, s._radii, s._hue_turns,
                           np.arange(len(s._centres)), len(s._centres))
        x, y, th = arena._last
        ports = tuple(np.zeros(arena.outputs[k].size) for k in PORTS)
        pose = np.zeros(3)
        fast.sense(x - 0.004, y, th - 0.01, x, y, th, arena._noise[0], ports, pose)
        s.sense(x - 0.004, y, th - 0.01, x, y, th, arena._noise[0], arena._sensor_ports,
                arena.pose)
        for a, b in zip(ports + (pose,), arena._sensor_ports + (arena.pose,)):
            assert a.tobytes() == b.tobytes()
        print("ok")
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert done.stdout.strip() == "ok", done.stderr
