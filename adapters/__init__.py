"""Simulator readers, installed as ``granfabric.adapters``.

Each public module reads one source's files and returns core objects
(:class:`granfabric.contacts.Frame`): :mod:`.lammps`, :mod:`.liggghts`,
:mod:`.yade` (tables) and :mod:`.yade_vtk` (VTK), and :mod:`.nscd` (the
frame files of granfabric's own solver, which it also writes).
:data:`granfabric.io.FORMATS` names them; :func:`granfabric.io.read` imports
a module only when its format is read.  The private modules are shared by
the readers: ``_text`` (opening plain, gzip, bz2 and xz files, heads for
sniffing), ``_table`` and ``_numparse`` (numeric tables, the compiled
parser), ``_dump`` (what LAMMPS and LIGGGHTS dumps share) and ``_frames``
(frames of files without interactions).  The physics modules of the core
never import from here; :mod:`granfabric.io` (the format table and the
neutral CSV) imports these modules only inside its functions.
"""
