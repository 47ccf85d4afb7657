"""The colony engine (JAX): plug-ins, one ant's walk, the colony's init/step/run.

Importing it turns on JAX's persistent compilation cache (:mod:`tgaco_jax.cache`), so that
a program compiled once on a machine is loaded, not compiled, by the next process.
"""

from ..cache import enable_compilation_cache

enable_compilation_cache()
