"""The engine network in the peer simulators: Nengo and ANNarchy (docs/design.md §8).

Each ``make`` function takes the network as neurosim built it (:class:`.reference.Net`) and
returns a :class:`.reference.Loop` over the same recurrent matrix, or raises ImportError when
the peer is not installed. Their sums run in their own order, so results agree with the
reference to rounding (checked with a tolerance), and each has its own timing of the first
step, given as ``lag``: the peer's ``act`` after k steps is the reference's after k + lag.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile

import numpy as np

from .reference import DECAY, DRIVE, Loop, Net


def nengo_loop(net: Net, threads: int = 1) -> tuple[Loop, int]:
    """Nengo 4: RectifiedLinear rate neurons fed through a discrete low-pass filter.

    Gain 1 and bias 0 make the rate max(J, 0), J the output of the filter
    v(t) = DECAY v(t-1) + u(t) applied to the recurrent sparse transform and to the drive:
    Nengo's native form of the leaky rate unit. Nengo is single-threaded (``threads`` unused).
    """
    import nengo

    n = net.n
    filt = nengo.synapses.LinearFilter([1.0], [1.0, -DECAY], analog=False)
    with nengo.Network(seed=1) as model:
        pop = nengo.Ensemble(n, 1, neuron_type=nengo.RectifiedLinear(), gain=np.ones(n),
                             bias=np.zeros(n))
        drive = nengo.Node(np.full(n, DRIVE))
        nengo.Connection(drive, pop.neurons, synapse=filt)
        nengo.Connection(pop.neurons, pop.neurons, synapse=filt,
                         transform=nengo.transforms.Sparse((n, n), init=net.recurrent.tocoo()))
    sim = nengo.Simulator(model, dt=1.0, progress_bar=False, optimize=True)
    out = sim.signals[sim.model.sig[pop.neurons]["out"]]
    return Loop(sim.run_steps, lambda: np.array(out)), 0


def annarchy_loop(net: Net, threads: int = 1) -> tuple[Loop, int]:
    """ANNarchy 5: ``v = DECAY*v + sum(exc) + drive; r = pos(v)``, compiled C++ (OpenMP).

    The weights come in through ``from_sparse`` (pre x post, so the transpose of neurosim's
    matrix), stored in ANNarchy's default format (LIL: faster than its CSR here). ANNarchy's
    CMake step runs ``python3 -m nanobind`` from PATH, so the running interpreter's bin goes
    first on PATH. Compiling takes 10-30 s per network.
    """
    os.environ["PATH"] = os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"]
    with contextlib.redirect_stdout(io.StringIO()):  # its banner
        import ANNarchy as ann

    neuron = ann.Neuron(parameters={"decay": DECAY, "drive": DRIVE},
                        equations=["v = decay * v + sum(exc) + drive", "r = pos(v)"])
    model = ann.Network()
    model.config(num_threads=threads)
    pop = model.create(net.n, neuron)
    model.connect(pop, pop, "exc").from_sparse(net.recurrent.T.tocsr())
    with contextlib.redirect_stdout(io.StringIO()):
        model.compile(directory=tempfile.mkdtemp(prefix="annarchy_"), silent=True)

    def run(steps: int) -> None:
        model.simulate(float(steps))  # dt = 1 ms: one step per ms

    # it adds the drive in the step that reads the sums, a tick before neurosim sees it
    return Loop(run, lambda: np.array(pop.r)), 1


PEERS = {"nengo": nengo_loop, "annarchy": annarchy_loop}
