"""Ground-truth contact on the ball from the plant's contact results (for logs and metrics only)."""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_hfp.surfaces.contact import contacts_on

__all__ = ["ContactGroundTruth"]

_NO_CONTACT = np.array([0.0, 0.0, 0.0, math.nan, math.nan, math.nan, 0.0])


class ContactGroundTruth(LeafSystem):
    """Total contact force on the ball and where it acts, from ContactResults.

    Never connected to a controller: it reads the simulation's contact
    solution, which a real robot does not have. The loggers read it once per
    logged sample (the control period) and the run's safety monitor reads the
    same cached value; without any contact in the results it costs one port
    read.

    Input ports:
        contact_results: (abstract) the plant's ContactResults.
    Output ports:
        contact: (7,) [F_W (3): total contact force of the environment on the
            ball, expressed in W, N; p_W (3): force-weighted centroid of the
            contact surfaces (or points), in W, m (NaN when no contact);
            in_contact (1): 1 when any contact touches the ball].
    """

    def __init__(self, plant, ball_geometry_id):
        super().__init__()
        self._ball_geometry = ball_geometry_id
        self._results = self.DeclareAbstractInputPort(
            "contact_results", plant.get_contact_results_output_port().Allocate()
        )
        self._value = np.empty(7)
        self.DeclareVectorOutputPort("contact", 7, self._calc)

    def _calc(self, context: Context, output: BasicVector) -> None:
        results = self._results.Eval(context)
        if results.num_hydroelastic_contacts() == 0 and results.num_point_pair_contacts() == 0:
            output.SetFromVector(_NO_CONTACT)
            return
        fx = fy = fz = px = py = pz = weight = 0.0
        touching = False
        for f, point in contacts_on(results, self._ball_geometry):
            x, y, z = f.tolist()
            fx, fy, fz = fx + x, fy + y, fz + z
            w = math.sqrt(x * x + y * y + z * z)
            cx, cy, cz = point.tolist()
            px, py, pz = px + w * cx, py + w * cy, pz + w * cz
            weight += w
            touching = True
        value = self._value
        value[:3] = fx, fy, fz
        value[3:6] = (px / weight, py / weight, pz / weight) if weight > 0 else (math.nan,) * 3
        value[6] = 1.0 if touching else 0.0
        output.SetFromVector(value)
