"""Simulator readers, installed as ``granfabric.adapters``.

Each module reads one simulator's files and returns core objects
(:class:`granfabric.contacts.Frame`). The core never imports from here.
"""
