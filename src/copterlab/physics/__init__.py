"""Pure, vectorised physical models. No I/O, no plotting, nothing of the project above.

Every function takes scalars or numpy arrays that broadcast, in SI units, and is written
with plain numpy arithmetic so that the same function also compiles under numba
(``numba.njit(f)``) for the hot loops of the search and the simulator: one model, one place.
"""
