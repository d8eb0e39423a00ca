"""Contact model of grasping links: anchored friction and soft-finger torsion (pybullet-notes, lift test).

Bullet's default friction is solved as two velocity constraints per contact point, recomputed each
step along the current sliding direction; under a sustained load (an object held against gravity)
the contact creeps a little every step, and a grasp that is force closure on paper slips out. The
``frictionAnchor`` flag makes Bullet keep a contact point's anchor between steps and push back on
any tangential drift from it, i.e. static friction: the coefficient (and so the friction cone) is
unchanged, only the solver's treatment of sticking contacts is. Spinning friction is the torsional
friction of a soft fingertip (the soft-finger contact model of ``quality.py``): a torque about the
contact normal bounded by ``spinning * F_normal``. Neither attaches the object to the hand.

:func:`set_contact_model` sets both on chosen links; :func:`contact_model` reads them back.
"""

from __future__ import annotations

from collections.abc import Iterable

from pregrasp_cli.errors import InputError


def _links(world, body: int, links: Iterable[str | int] | None) -> list[int]:
    p = world._p
    if links is None:
        return [-1, *range(p.getNumJoints(body))]
    out = []
    for link in links:
        if isinstance(link, int):
            out.append(link)
        elif body == world.robot:
            out.append(world.link_id(link))
        else:
            names = {p.getJointInfo(body, j)[12].decode(): j for j in range(p.getNumJoints(body))}
            if link not in names:
                raise InputError(f"no link {link!r} in body {body}", field="links")
            out.append(names[link])
    return out


def set_contact_model(world, body: int, links: Iterable[str | int] | None = None, *, anchor: bool = True,
                      spinning: float | None = None, rolling: float | None = None) -> list[int]:
    """Set anchored friction and torsional/rolling friction on links of ``body`` (lasts until a reset).

    Parameters
    ----------
    world : pregrasp_cli.sim.World
        The World whose client holds ``body``.
    body : int
        Body id (the robot, an object, a free hand).
    links : iterable of str or int, optional
        Link names (robot links by the World's index) or ids; ``None`` = every link and the base.
    anchor : bool
        Bullet's ``frictionAnchor`` flag (static-friction anchors; coefficients unchanged).
    spinning, rolling : float, optional
        Spinning (torsional, m) and rolling friction coefficients; ``None`` leaves them as they are.

    Returns
    -------
    list of int
        The link ids that were changed.
    """
    for name, v in (("spinning", spinning), ("rolling", rolling)):
        if v is not None and not v >= 0:
            raise InputError(f"must be >= 0, got {v!r}", field=name)
    ids = _links(world, body, links)
    kw = {"frictionAnchor": int(bool(anchor))}
    if spinning is not None:
        kw["spinningFriction"] = float(spinning)
    if rolling is not None:
        kw["rollingFriction"] = float(rolling)
    for link in ids:
        world._p.changeDynamics(body, link, **kw)
    return ids


def contact_model(world, body: int, link: int = -1) -> dict[str, float]:
    """Lateral, spinning and rolling friction of one link (pybullet cannot report the anchor flag)."""
    info = world._p.getDynamicsInfo(body, link)
    return {"lateral": float(info[1]), "rolling": float(info[6]), "spinning": float(info[7])}


__all__ = ["contact_model", "set_contact_model"]
