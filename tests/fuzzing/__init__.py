"""Mutation fuzzing of the readers against an independent strict parse.

* :mod:`.mutators`: seeded mutations of the bytes and lines of real fixtures;
* :mod:`.oracle`: strict parsers written apart from ``adapters/``, giving
  either "invalid" or the quantities a reader must return;
* :mod:`.cases`: the fixtures and the case construction, ``(fixture, kind, seed)``;
* :mod:`.runner`: runs cases in worker processes with a timeout and a memory
  limit, and classifies each outcome.
"""
