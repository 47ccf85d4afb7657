"""The exact searches in compiled code (numba): A* over cells or (cell, move) states
(:mod:`~tgaco_jax.exact.states`) and the geodesic field's Dijkstra
(:mod:`~tgaco_jax.exact.field`), on the data structures of :mod:`~tgaco_jax.exact.store`."""
