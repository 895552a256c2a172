"""The identified parameter set: the prior's parameter file with a ``dynamics`` section
(:class:`~sixplusthree.parameters.Dynamics`: every body's ten dynamic parameters, the rotor
inertias and the friction of a physically consistent full set, :mod:`.consistent`) and a source
for every one of those numbers: "identified" with the standard deviation of the base parameter
it leads (the dependent parameters keep their values in that base parameter's combination),
"weakly identified" above :data:`IDENTIFIABLE_REL_STD`, or the prior's value where the torques
do not see the parameter on its own. ``--params DIR/identified.yaml`` then loads it everywhere
(``model.loading.load_robot`` writes the inertias and rotor inertias into the model)."""

from __future__ import annotations

import numpy as np

from .base import BaseParameters
from .regressor import ParameterLayout

#: a base parameter is identifiable when its relative standard deviation is at most this (0.5 %:
#: an error of 3 % is then 6 standard deviations)
IDENTIFIABLE_REL_STD = 0.005


def dynamics_document(params, layout: ParameterLayout, pi: np.ndarray, suffix: str, note: str) -> dict:
    """The prior's parameter file (``params``: a set name or file) as a dict, named
    ``<name>_<suffix>``, ``note`` appended to its description, with the ``dynamics`` section of
    the full parameter vector pi (its sources left to the caller)."""
    from ..parameter_files import read_parameter_text, resolve_path, safe_yaml_load

    path = resolve_path(params)
    doc = safe_yaml_load(read_parameter_text(path), str(path))
    doc["name"] = f"{doc['name']}_{suffix}"[:64]
    doc["description"] = f"{doc['description']} {note}"
    doc["dynamics"] = {
        "bodies": {b: [float(v) for v in pi[10 * k : 10 * k + 10]] for k, b in enumerate(layout.bodies)},
        "rotor_inertia": [float(v) for v in pi[layout.rotor]],
        "coulomb": [float(v) for v in pi[layout.coulomb]],
        "viscous": [float(v) for v in pi[layout.viscous]],
    }
    doc["sources"] = dict(doc.get("sources") or {})
    doc["sources"]["dynamics"] = note
    return doc


def identified_document(params, layout: ParameterLayout, base: BaseParameters, est, pi: np.ndarray, prior_pi: np.ndarray,
                        log_name: str) -> dict:
    """The YAML document (a dict) of the identified set (see the module doc): ``params`` the
    prior's set name or file, ``est`` the :class:`~.estimate.Estimate`, pi the consistent full
    set, prior_pi the prior's, ``log_name`` the log it came from (named in the description)."""
    doc = dynamics_document(params, layout, pi, "identified",
                            f"Dynamic parameters identified from {log_name} (sixplusthree identify estimate).")
    lead = {int(j): i for i, j in enumerate(base.independent)}
    src = doc["sources"]
    for j, n in enumerate(layout.names()):
        if j in lead:
            i = lead[j]
            rel = est.std[i] / max(abs(est.beta[i]), 1e-300)
            quality = "identified" if rel <= IDENTIFIABLE_REL_STD else "weakly identified"
            src[f"dynamics.{n}"] = (f"{quality}: {pi[j]:.6g}, standard deviation {est.std[i]:.3g} ({rel:.2%}) of its base "
                                    f"parameter {est.names[i]} = {est.beta[i]:.6g}; prior {prior_pi[j]:.6g}")
        else:
            src[f"dynamics.{n}"] = f"{pi[j]:.6g}, prior {prior_pi[j]:.6g}: not seen by the torques on its own (only within base parameters)"
    return doc
