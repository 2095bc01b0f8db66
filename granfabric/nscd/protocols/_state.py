"""Measures and resets of a simulation's state shared by the protocols."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..solver import ContactDynamics

__all__ = ["mean_coordination", "quench", "rms_velocity"]


def mean_coordination(sim: ContactDynamics) -> float:
    """``2 N_c / P`` over the last step's force-carrying (``P . n > 0``) particle-particle contacts.

    For polygons (a simulation with contact ``group`` s) ``N_c`` counts the
    pairs: the two points of an edge-edge contact are one contact.
    """
    if sim.c1.size == 0:
        return 0.0
    pn = np.einsum("ij,ij->i", sim.P, sim.normal)
    pp = (pn > 0) & (sim.c2 >= 0)
    group = getattr(sim, "group", None)
    if group is not None:
        return 2.0 * np.unique(group[pp]).size / sim.n_particles
    return 2.0 * pp.sum() / sim.n_particles


def rms_velocity(sim: ContactDynamics) -> float:
    """``sqrt(2 KE / (P <m>))``: the particles' rms velocity, rotation included."""
    return float(np.sqrt(2 * sim.kinetic_energy() / sim.n_particles / sim.m.mean()))


def quench(sim: ContactDynamics) -> None:
    """Zero the velocity of every particle and of every force-controlled wall."""
    sim.v[:] = 0.0
    sim.w[:] = 0.0
    for wl in sim.walls:
        if wl.mode == "force":
            wl.velocity = 0.0
