"""Reading the plant's ContactResults from the side of one geometry (ground truth, metrics only).

Drake reports a hydroelastic contact's force ``F_Ac_W`` on the body of the
geometry ``id_M`` of its contact surface, and a point-pair contact's
``contact_force`` on body B (geometry ``id_B``). :func:`contacts_on` turns
either into the force on a chosen geometry, so the sign rule lives here once.
"""

from collections.abc import Iterator

import numpy as np

__all__ = ["contacts_on"]


def contacts_on(results, geometry_id, others=None) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """(force on ``geometry_id`` in W, N; contact point in W, m) for each contact it is in.

    Args:
        results: the plant's ContactResults.
        geometry_id: the geometry whose side is taken (e.g. the tool ball).
        others: if given, only contacts with one of these geometries count.
    """
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        if surface.id_M() == geometry_id:
            other, sign = surface.id_N(), 1.0
        elif surface.id_N() == geometry_id:
            other, sign = surface.id_M(), -1.0
        else:
            continue
        if others is None or other in others:
            yield sign * info.F_Ac_W().translational(), surface.centroid()
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        pair = info.point_pair()
        if pair.id_B == geometry_id:
            other, sign = pair.id_A, 1.0
        elif pair.id_A == geometry_id:
            other, sign = pair.id_B, -1.0
        else:
            continue
        if others is None or other in others:
            yield sign * info.contact_force(), info.contact_point()
