"""The ``dynamics table`` study (Sections IX-XII) as a :class:`~sixplusthree.study.Study`:
:data:`TABLE` computes with :func:`.table.compute` and writes the dynamic quantities over the
translational and orientational grids as CSV and compressed NPZ, the leg model over a grid of leg
angles, the counterweight cases, the felt-mass breakdown, five figures (:mod:`.figures`),
``report.md``, ``README.md`` (the columns and units) and ``summary.json``."""

from __future__ import annotations

import math

import numpy as np

from .. import io
from ..io import OutputSet
from ..paper import PAPER
from ..study import Study
from .capability import DIRECTIONS
from .counterweights import rms
from .figures import table_figures
from .gravity import MOUNTINGS, gravity_vector
from .reflected import CATEGORIES
from .table import TableOptions, TableResult, compute

__all__ = ["TABLE", "TableOptions", "columns_readme", "report_markdown", "write_table"]


def _pose_columns(d: dict[str, np.ndarray], tau_none: np.ndarray, tau_opt: np.ndarray) -> dict[str, np.ndarray]:
    c: dict[str, np.ndarray] = {}
    for k, a in enumerate("xyz"):
        c[f"{a}_m"] = d["position_m"][:, k]
    for k, a in enumerate(("roll", "pitch", "yaw")):
        c[f"{a}_rad"] = d["rpy_rad"][:, k]
    for k in range(3):
        c[f"beta{k + 1}_rad"] = d["beta_rad"][:, k]
    for k in range(9):
        c[f"theta{k // 3 + 1}{k % 3 + 1}_rad"] = d["actuated_rad"][:, k]
    for name, key in (("perceived_mass", "perceived_mass"), ("perceived_mass_beta_free", "perceived_mass_free")):
        for k, a in enumerate("xyz"):
            c[f"{name}_{a}_kg"] = d[key][:, k]
    for k, a in enumerate("xyz"):
        c[f"rotational_inertia_{a}_kg_m2"] = d["rotational_inertia"][:, k]
    for k in range(9):
        c[f"gravity_torque{k // 3 + 1}{k % 3 + 1}_nm"] = d["gravity_torques_nm"][:, k]
    c["peak_static_torque_none_nm"] = np.abs(tau_none).max(axis=1)
    c["peak_static_torque_file_nm"] = np.abs(d["gravity_torques_nm"]).max(axis=1)
    c["peak_static_torque_optimum_nm"] = np.abs(tau_opt).max(axis=1)
    c["leg_mass_rel_error"] = d["leg_mass_rel_error"]
    c["leg_gravity_abs_error_nm"] = d["leg_gravity_abs_error_nm"]
    c["leg_accel_rel_error"] = d["leg_accel_rel_error"]
    for key, tag in (("acc_peak", "peak"), ("acc_cont", "continuous"), ("acc_peak_free", "peak_beta_free")):
        if key in d:
            for k, dn in enumerate(DIRECTIONS):
                unit = "rad_s2" if "r" in dn else "m_s2"
                c[f"max_accel_{tag}_{dn.replace('+', 'p').replace('-', 'm')}_{unit}"] = d[key][:, k]
    return c


def columns_readme(result: TableResult) -> str:
    """``README.md`` of the table: every column and array with its unit and meaning."""
    options, name, torques = result.options, result.params_name, result.robot_numbers["torque_limits_nm"]
    return f"""# Dynamics table: columns and units

Parameter set `{name}`, mounting `{options.mounting}` (gravity {gravity_vector(options.mounting).tolist()} m/s^2
in base axes). SI units throughout; angles in rad. Every row is one reachable pose within the URDF
joint limits (the IK's working branch +/outer/p; collisions are not checked).

## `translational.csv`, `orientational.csv` (one row per pose)
| columns | unit | meaning |
|---|---|---|
| `x_m, y_m, z_m` | m | platform frame origin O' in the base frame |
| `roll_rad, pitch_rad, yaw_rad` | rad | Q = Rz(yaw) Ry(pitch) Rx(roll) |
| `beta1_rad .. beta3_rad` | rad | redundant angles |
| `theta11_rad .. theta33_rad` | rad | the nine motor angles, leg 1 (theta11, theta12, theta13), leg 2, leg 3 |
| `perceived_mass_{{x,y,z}}_kg` | kg | 1 / (Lambda^-1)_kk along the base axes, beta held (the collaborative mode) |
| `perceived_mass_beta_free_{{x,y,z}}_kg` | kg | the same with the redundant angles free |
| `rotational_inertia_{{x,y,z}}_kg_m2` | kg m^2 | 1 / (Lambda^-1)_kk of the angular rows, beta held |
| `gravity_torque11_nm .. gravity_torque33_nm` | N m | static motor torques g_a = G^T g with the parameter set's counterweights |
| `peak_static_torque_{{none,file,optimum}}_nm` | N m | max over the nine motors of |g_a|: no counterweights, the set's, the optimum (counterweights.csv) |
| `leg_mass_rel_error` | 1 | ||M_a - blockdiag(M_i)||_F / ||M_a||_F, the paper's leg model (eqs. 41-42) against the exact model |
| `leg_gravity_abs_error_nm` | N m | max_k |g_a - tau_g|_k |
| `leg_accel_rel_error` | 1 | relative error of the motor accelerations the leg model predicts for tau = g_a + 1 N m |
| `max_accel_{{peak,continuous}}_{{px,mx,py,my,pz,mz}}_m_s2` | m/s^2 | largest platform acceleration from rest along +-x, +-y, +-z (rotation zero), beta held, with the peak ({torques['peak']} N m) or continuous ({torques['continuous']} N m) torque limit, gravity included |
| `max_accel_{{peak,continuous}}_{{prx,..,mrz}}_rad_s2` | rad/s^2 | the same for angular accelerations about the base axes (linear zero) |

## `translational.npz`, `orientational.npz`
The same quantities as arrays, plus `mass_matrix` (N, 9, 9) kg m^2 (exact, motor coordinates),
`gravity_torques_nm` (N, 9), `leg_mass_matrices` (N, 3, 3, 3) and `leg_gravity_torques_nm` (N, 3, 3)
(the paper's leg model per leg), `reflected_inertia` and `reflected_inertia_beta_free` (N, 6, 6), rows and
columns [linear xyz; angular xyz] at the platform frame in base axes (kg, kg m, kg m^2),
`tau_none_nm`, `tau_optimum_nm` (N, 9).

## `leg_model.csv`
The paper's leg model of leg 1 on a grid of its motor angles (step {options.leg_step_deg} deg around the
reference pose; assemblies within 10 deg of a straight elbow or five-bar are left out): `theta1_rad ..
theta3_rad`, the six entries `M11_kg_m2 .. M33_kg_m2` of the symmetric 3 x 3 mass matrix and
`tau_g1_nm .. tau_g3_nm`.

## `counterweights.csv`
One row per case (`none`, `file`, `optimum`) and mounting: masses (kg) and positions (m along the
link axis from its joint) per leg, RMS and peak static torque over the translational grid (N m).

## `breakdown.csv`
The contribution of each group of bodies to the felt mass at the reference pose (kg; angular rows kg m^2),
beta held: the kinetic-energy share of the motion a force along the axis produces.
"""


def write_table(result: TableResult, out: OutputSet) -> None:
    """The table's files (module docstring) through ``out``."""
    options, tr, ori, tau, tau_or = result.options, result.tr, result.ori, result.tau, result.tau_or
    breakdown, breakdown_rot, legtab = result.breakdown, result.breakdown_rot, result.legtab
    cwrows = []
    for mount in MOUNTINGS:
        for case, cws in result.counterweights.items():
            desc = "; ".join(f"{c.link} {c.mass:.4f} kg at {c.position:+.4f} m" for c in cws) or "-"
            cwrows.append([mount, case, desc, f"{3 * sum(c.mass for c in cws):.4f}", f"{rms(tau[mount][case]):.6g}",
                           f"{np.abs(tau[mount][case]).max():.6g}"])
    out.write("counterweights.csv", io.csv_bytes(
        ["mounting", "case", "counterweights_per_leg", "total_mass_kg", "rms_static_torque_nm", "peak_static_torque_nm"], cwrows))
    out.write("breakdown.csv", io.csv_bytes(
        ["category", "x_kg", "y_kg", "z_kg", "rx_kg_m2", "ry_kg_m2", "rz_kg_m2"],
        [[c] + [f"{breakdown[a][c]:.6g}" for a in "xyz"] + [f"{breakdown_rot[a][c]:.6g}" for a in "xyz"] for c in CATEGORIES]))
    out.write("translational.csv", io.csv_table(_pose_columns(tr, tau[options.mounting]["none"], tau[options.mounting]["optimum"])))
    out.write("orientational.csv", io.csv_table(_pose_columns(ori, tau_or[0], tau_or[1])))
    out.write("translational.npz", io.npz_bytes({**tr, "tau_none_nm": tau[options.mounting]["none"],
                                                          "tau_optimum_nm": tau[options.mounting]["optimum"]}))
    out.write("orientational.npz", io.npz_bytes({**ori, "tau_none_nm": tau_or[0], "tau_optimum_nm": tau_or[1]}))
    out.write("leg_model.csv", io.csv_table(legtab))
    out.write("leg_model.npz", io.npz_bytes(legtab))
    out.write("README.md", columns_readme(result))
    figs = table_figures(result)
    for name, data in figs.items():
        out.write(name, data)
    out.write("report.md", report_markdown(result.summary(), list(figs)))



def report_markdown(s: dict, figs: list[str]) -> str:
    """``report.md`` of the table: the paper's numbers against ours (kg, m/s^2, rad/s^2, N m)."""
    ref = s["reference_perceived_mass_kg"]
    rf = s["reference_perceived_mass_beta_free_kg"]
    ac = s["reference_max_acceleration_continuous_torque_si"]
    ap = s["reference_max_acceleration_peak_torque_si"]
    pk = s["peak_static_torque_nm"]
    rm = s["rms_static_torque_nm"]
    le = s["leg_model_error"]
    g = s["grid"]
    lines = [
        f"## Dynamics ({s['params']}, {s['mounting']})",
        "",
        f"Exact 9 x 9 model in the motor coordinates, the paper's leg model (eqs. 41-42), the inertia felt at the platform "
        f"frame, static torques and the acceleration capability over a translational grid (step {g['step_m'] * 1e3:.0f} mm, "
        f"|x|, |y| <= {g['xy_half_m'] * 1e3:.0f} mm, z in [{g['z_range_m'][0] * 1e3:.0f}, {g['z_range_m'][1] * 1e3:.0f}] mm, Q = I: "
        f"{s['n_poses_translational']} reachable poses) and a roll-pitch grid at (0, 0, 350) mm (step {math.degrees(g['orient_step_rad']):g} deg, "
        f"+-{math.degrees(g['orient_max_rad']):g} deg: {s['n_poses_orientational']} poses).",
        "",
        "| quantity | paper | ours |",
        "|---|---|---|",
        f"| moving mass | {PAPER['moving_mass_kg']:g} kg | {s['moving_mass_kg']:.3f} kg |",
        f"| counterweights | {PAPER['counterweight_mass_kg']:g} kg | {s['counterweight_mass_kg']:.3f} kg |",
        f"| perceived mass x, y at the reference pose (beta held) | about 0.5 kg | {ref['x']:.3f}, {ref['y']:.3f} kg |",
        f"| perceived mass z | about 0.35 kg | {ref['z']:.3f} kg |",
        f"| perceived mass x, y, z with beta free | - | {rf['x']:.3f}, {rf['y']:.3f}, {rf['z']:.3f} kg |",
        f"| max. vertical acceleration (+z / -z) | about 25 m/s^2 | {ac['+z']:.1f} / {ac['-z']:.1f} m/s^2 (continuous torque), "
        f"{ap['+z']:.0f} / {ap['-z']:.0f} (peak torque) |",
        f"| max. horizontal acceleration (x / y) | about 10 m/s^2 | {ac['+x']:.1f} / {ac['+y']:.1f} m/s^2 (continuous), "
        f"{ap['+x']:.0f} / {ap['+y']:.0f} (peak) |",
        f"| max. angular acceleration (rx / ry / rz) | about 145 rad/s^2 | {ac['+rx']:.0f} / {ac['+ry']:.0f} / {ac['+rz']:.0f} rad/s^2 "
        f"(continuous), {ap['+rx']:.0f} / {ap['+ry']:.0f} / {ap['+rz']:.0f} (peak) |",
        "",
        "Perceived mass over both grids (beta held): " + ", ".join(
            f"{a} {s['perceived_mass_kg'][a]['min']:.3f}-{s['perceived_mass_kg'][a]['max']:.3f} kg" for a in "xyz") + ".",
        "",
        "Static motor torques over the translational grid (peak / RMS, N m):",
        "",
        "| mounting | no counterweights | parameter file | optimum |",
        "|---|---|---|---|",
    ]
    for m in MOUNTINGS:
        lines.append(f"| {m} | " + " | ".join(f"{pk[m][c]:.4g} / {rm[m][c]:.4g}" for c in ("none", "file", "optimum")) + " |")
    o = s["counterweight_optimum"]
    lines += [
        "",
        "Optimum (same total mass, per leg): " + "; ".join(f"{c['link']} {c['mass_kg']:.4f} kg at {c['position_m']:+.4f} m" for c in o["optimum"])
        + f" (felt mass at the reference {o['felt_mass_optimum_kg']['x']:.3f} / {o['felt_mass_optimum_kg']['z']:.3f} kg in x / z). "
        "Upside down every static torque changes sign, so the optimum is the same.",
        "",
        f"Leg model (1/3 of the end-effector at each S_i, legs decoupled) against the exact model: relative error of M "
        f"median {le['translational']['median_mass_rel']:.3f}, worst {s['worst_leg_model_mass_rel_error']:.3f}; "
        f"worst gravity error {le['translational']['worst_gravity_abs_nm']:.4f} N m (translation); "
        f"worst relative error of the predicted accelerations {le['translational']['worst_accel_rel']:.3f}.",
        "",
    ]
    lines += [f"![{f}]({f})" for f in figs]
    return "\n".join(lines) + "\n"


TABLE = Study("dynamics.table", "Leg model vs exact, perceived mass, counterweights, acceleration capability",
              TableOptions, compute, write_table)
