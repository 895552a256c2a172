# Parameter set of the paper's workspace study (Section VII). SI units: m, rad, kg, kg m^2, N m.
name: prototype
description: The prototype of Section IX (alpha = 180 deg) with the gripper of Section VIII on legs 1 and 3.
geometry:
  R_b: 0.250            # base circumradius, Sec. VII
  R_p: 0.125            # platform circumradius, Sec. VII
  l_e1: 0.050           # link i1, Sec. VII
  l2: 0.300             # Sec. VII
  l3: 0.300
  l4: 0.050
  l5: 0.300
  l6: 0.150
  l7: 0.150
  alpha: 3.141592653589793    # 180 deg, final design, Sec. II
  alpha_reading: outward      # link i1 leans outwards (conventions.md; see README, modelling)
redundancy:
  mode: gripper
  beta: [1.5707963267948966, 1.5707963267948966, 1.5707963267948966]   # 90 deg mid-range, Sec. VIII / Algorithm 1
  beta_limits: [1.0471975511965976, 2.0943951023931957]  # [60, 120] deg mechanical stops, Sec. VIII
gripper:
  A: 0.025                      # maximum opening of each finger, eq. (40), Sec. VIII
  legs: [1, 3]                  # jaws driven by beta_1 and beta_3, eq. (40)
  beta_2: 1.5707963267948966    # beta_2 held at 90 deg, Sec. IX
  closing_azimuth: 0.5235987755982988   # 30 deg: closing axis u_g in the platform plane, between legs 1 and 3 (assumed)
  pivot_height: 0.025           # jaw crank pivots above the platform plane, clears the 7.5 mm cylinders + 5 mm (assumed)
  jaw_length: 0.050             # finger length along z' (assumed)
  crank_mass: 0.005             # crank of the second parallelogram (Fig. 9), 25 mm carbon/aluminium strip with two pins, estimate; bounded by the felt 0.335-0.35 kg in z (Sec. XI, see inertia)
  jaw_mass: 0.015               # finger with its distal parallelogram member, 50 mm printed/aluminium, estimate; bounded as crank_mass
limits:
  spherical_range: 2.6179938779914944        # +-150 deg, 4-R spherical joints [22], Sec. VII-A
  spherical_angle_convention: link3_link4    # angle between axis of link i3 and direction of link i4
  min_S_to_axis1: 0.020                      # Sec. VII-A
  s2_s7_angle: [0.17453292519943295, 2.9670597283903604]   # [10, 170] deg, Sec. VII-A
  link_radius: 0.0075                        # Sec. VII-A
  safety_distance: 0.005                     # Sec. VII-A
  platform_min_z: 0.0                        # base plane is the lower workspace boundary
  platform_body: spokes                      # collision bodies of the platform: none, spokes or triangle. Spokes: in the prototype
                                             # (Figs. 8-9) the d_i are virtual joints of parallelogram linkages that reach out from the
                                             # central body towards each d_i; no member joins two d_i (a triangle would be a body the
                                             # prototype does not have)
  platform_plate: null                       # optional disc under the platform {radius, thickness} (m); none in Figs. 8-11
motor: &ec90
  model: Maxon EC 90 flat, 260 W, 48 V, Hall sensors (variant 500267), direct drive (Sec. IX)
  mass: 0.985                 # kg per motor, data sheet (maxon 500267 catalogue value, as quoted by third-party code; not read from maxon directly)
  rotor_inertia: 5.06e-4      # kg m^2 (5060 g cm^2), data sheet (500267), used as joint armature
  torque_continuous: 0.964    # N m, data sheet nominal (max. continuous) torque of 500267 at 4.06 A
  torque_peak: 5.0            # N m, estimate: short-time drive current limit (about 22 A at 0.231 N m/A) used as URDF effort, below the data sheet stall torque (9.41 N m on maxon's current page, 13.1 N m in the 2022 catalogue)
  velocity_limit: 10.0        # rad/s, estimate, well below the no-load speed (data sheet 1960 rpm = 205 rad/s)
  encoder_counts: 16384       # counts per turn with quadrature, Sec. IX
  radius: 0.045               # m, 90 mm housing diameter, data sheet
  thickness: 0.030            # m, flat motor housing, estimate
  plane_offset: 0.066         # m, gap between the five-bar plane and the near face of motors i2/i3 on link i1 (their centres
                              # 81 mm from e_i1), bounds [0, 0.5] m. Estimate: (a) the 0.68 kg steel counterweight of link i2
                              # (sphere of radius 27 mm, 66 mm behind F_i, in the five-bar plane) and the hubs of links i2/i6
                              # must pass the housings (radius 45 mm about e_i2): the gap exceeds about 35 mm; (b) fitted: it
                              # sets the motors' inertia about e_i1, which x-y motions turn and z motions hardly do, so it is
                              # the part that sets the felt mass in x-y (see inertia); the simulated experiment read the
                              # paper's way then gives 0.375 kg (the fit: beta-free felt mass at the reference pose 0.40 kg,
                              # times the 0.94 that the +-150 mm strokes read of it)
inertia:
  # Estimates (no masses in the paper), chosen so that (a) the moving mass is the 11.2 kg of Sec. IX with
  # six data-sheet motors (5.91 kg) and 2.8 kg of counterweights, leaving 2.49 kg for brackets, links,
  # platform and gripper; (b) "most of the moving mass is located very close to the base" (Sec. IX): the
  # brackets at F_i and counterweights pivoting at F_i carry it; (c) the felt mass of Sec. XI. Collaborative
  # mode (eq. 44, Algorithm 1) renders the beta-FREE inertia (its PD error, from FK then IK, is a self-motion),
  # so the target is the simulated experiment (simulate interaction: +-150 mm at 1.5 Hz in x, y, +-100 mm at
  # 2.3 Hz in z) read the paper's way (peak force over peak acceleration per stroke, median), in
  # analysis/felt_mass.py. z binds: the end-effector moves rigidly up and down and adds its whole mass to z;
  # the paper's z reading is 7 N / 20.9 m/s^2 = 0.335 kg (0.35 kg in the text), so the end-effector is
  # platform 0.050 + 3 links i4 0.025 + cranks and jaws 2 x (0.005 + 0.015) = 0.165 kg, and the counterweight
  # mass is split between links i2 and i6 (same statics) for the least beta-free felt mass. x-y: the paper's
  # "0.5 kg (10 m/s^2, 5 N)" is not self-consistent with its +-150 mm at 1.5 Hz (13.3 m/s^2); 5 N at 13.3
  # m/s^2 is 0.375 kg, and 0.5 kg would need 6.7 N there, above the "less than 6 N" of Fig. 17: the target is
  # 0.375 kg, set by motor.plane_offset.
  tube_radius: 0.010          # m, 20 mm carbon tube for link inertia tensors, estimate
  link1: {mass: 0.5953}       # bracket at F_i carrying motors i2 and i3, their mounts and the bearings of links i2/i6: the rest of the 11.2 kg, estimate
  link2: {mass: 0.050}        # 300 mm carbon tube 20 x 1 mm (28 g) + two aluminium inserts, estimate
  link3: {mass: 0.050}        # 450 mm carbon tube i3+i7 (42 g) + inserts, estimate
  link4: {mass: 0.025}        # the virtual link i4: the 50 mm parallelogram members of Fig. 8 (carbon) + half of the 4-R spherical joint [22], estimate; bounded by the felt z of Sec. XI (above)
  link5: {mass: 0.040}        # 300 mm carbon tube + inserts, estimate
  link6: {mass: 0.040}        # 150 mm carbon tube + two bearing housings, estimate
  platform: {mass: 0.050}     # light central body (carbon plate, printed pivots) carrying the three parallelogram linkages (Figs. 8-9), estimate; bounded by the felt z of Sec. XI (above)
  counterweights:             # per leg 0.6803 + 0.2530 kg, 3 x 0.9333 = 2.8 kg (Sec. IX); both pivot at F_i, next to the base
    # static balance of the five-bar with 1/3 of the end-effector at S_i: the moment m r of each cancels the
    # moment of the links about F_i in theta_i2 and theta_i3 (link i6 is parallel to link i7 in the
    # parallelogram, so a mass on link i6 balances link i3); positions = moment / mass; the split of the mass
    # between the two (same statics) gives the least beta-free felt mass: the optimum of `dynamics table`
    # (counterweights.csv, 50 mm grid), rounded
    - {link: link2, position: -0.06615, mass: 0.6803}   # on a rear extension of link i2 behind F_i
    - {link: link6, position: 0.04447, mass: 0.253}   # on link i6, which points away from S_i (parallel to link i7)
jig:                          # the configuration the calibration jig imposes on all nine DOF (Sec. X)
  position: [0.0, 0.0, 0.35]  # m, the reference position of Sec. VII-B
  rpy: [0.0, 0.0, 0.0]        # rad, platform level (Q = I)
  beta: [1.5707963267948966, 1.5707963267948966, 1.5707963267948966]   # 90 deg, mid-range of beta_limits
sources:
  jig: estimate; Sec. X describes the jig (a peg from the base to the platform that constrains all nine DOF) but not its configuration; the reference pose of Sec. VII-B with beta mid-range is assumed
  geometry: Section VII of the paper
  limits: Section VII-A of the paper
  motor: Section IX (EC 90 flat 260 W, 16384 counts/turn); mass, rotor inertia, nominal and stall torque from the data sheet of variant 500267 (as quoted in third-party code of maxon's product page and 2022 EC-flat catalogue); peak torque and velocity limit estimates
  inertia: estimates (no masses in the paper); totals equal to the 11.2 kg moving mass and 2.8 kg counterweights of Section IX; end-effector masses bounded by the perceived inertia in z measured in Section XI (0.35 kg), the offset of motors i2/i3 from the five-bar plane fitted to the self-consistent x-y reading of Section XI (0.375 kg), both for the beta-free inertia that the collaborative mode renders
