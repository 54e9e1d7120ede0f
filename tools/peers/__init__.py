"""The benchmark's reference runs of the engine network (tools/bench_engine.py).

:mod:`.reference` holds the hand-written loops over neurosim's own matrix (the numpy + scipy
floor and a numba loop, both in neurosim's arithmetic order, so they check results bit for
bit) and the memory-bandwidth bound; :mod:`.simulators` the peer simulators Nengo and
ANNarchy running the same network.
"""
