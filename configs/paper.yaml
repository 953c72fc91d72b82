# The seed scenario of Li, Zhu, Xiao, "Study on the Frontal Collision Safety of Trains Based on
# Collision Dynamics", Appl. Sci. 2023, 13, 10805 (section 4.1): a moving 4-car trainset hits a
# standing trainset of the same configuration at 48 km/h.
#
# SI units throughout (the unit of every key is stated once, in the schema: `crash-env schema`
# or src/crash_env/config/). Tags on each value:
#   [paper T.A2]  paper Table A2 (inertia)      [paper T.A3]  Table A3 (suspension)
#   [paper T.2]   Table 2 (absorbers)           [paper T.3]   Table 3 (crush sections)
#   [paper 4.1]   section 4.1 (scenario)
#   [ref ...]     a published value named in docs/references.md (section given)
#   [assumption]  the paper leaves this open (docs/model.md "open"); our choice, with the reason.
#                 Those that can move a result have a range, a distribution and its why in the
#                 `uncertainty:` section at the end, under a short name (the value here is its nominal).
# Axes: x forward (moving train's travel), y left, z up; heights above the rail top.

name: paper-48kmh-4car

car_types:
  cab_car:                      # A1 and A4
    carbody:
      mass: 35542.0             # [paper T.A2]
      roll_inertia: 82867.0     # [paper T.A2]
      pitch_inertia: 1.68e6     # [paper T.A2]
      yaw_inertia: 1.69e6       # [paper T.A2]
    carbody_cg_height: 1.75     # [assumption] typical high-speed EMU carbody CG height
    bogie_half_spacing: 8.75    # [assumption] 17.5 m bogie centre distance (CR400-type)
    front_bogie: trailer        # [assumption] paper does not say which bogies are powered:
    rear_bogie: trailer         #   cab cars trailer, intermediate cars motor (2M2T unit)
    front_end: {kind: cab, distance: 14.0}           # [assumption] 27 m cab car, nose 14 m ahead of CG
    rear_end: {kind: intermediate, distance: 13.0}   # [assumption]
  intermediate_car:             # A2 and A3
    carbody:
      mass: 33937.0             # [paper T.A2]
      roll_inertia: 86337.0     # [paper T.A2]
      pitch_inertia: 1.95e6     # [paper T.A2]
      yaw_inertia: 1.95e6       # [paper T.A2]
    carbody_cg_height: 1.75     # [assumption] as cab car
    bogie_half_spacing: 8.75    # [assumption] as cab car
    front_bogie: power          # [assumption] see cab_car
    rear_bogie: power
    front_end: {kind: intermediate, distance: 12.5}  # [assumption] 25 m intermediate car
    rear_end: {kind: intermediate, distance: 12.5}    # [assumption]

bogie_types:
  power:
    frame: {mass: 3671.0, roll_inertia: 2895.0, pitch_inertia: 1838.0, yaw_inertia: 4582.0}  # [paper T.A2]
    wheelset: {mass: 2177.0, roll_inertia: 1581.0, yaw_inertia: 1607.0,                     # [paper T.A2]
               spin_inertia: 150.0}   # [assumption] the paper gives none (its Eq. 2 leaves the spin out); the
                                #   trailer's wheels and discs (below) plus a gear wheel and the traction motor's
                                #   rotor, which turns with the wheelset at the gear ratio squared (range 110-250:
                                #   no motor to a ~10 kg m^2 rotor at ratio ~2.8). Adds I / r0^2 = 709 kg to x
    half_wheelbase: 1.25        # [assumption] 2.5 m wheelbase (CRH3/CR400 bogies)
    wheel_radius: 0.46          # [assumption] 920 mm new wheel diameter
  trailer:
    frame: {mass: 2724.0, roll_inertia: 2148.0, pitch_inertia: 1364.0, yaw_inertia: 3399.0}  # [paper T.A2]
    wheelset: {mass: 1642.0, roll_inertia: 1192.0, yaw_inertia: 1212.0,                     # [paper T.A2]
               spin_inertia: 110.0}   # [assumption] the paper gives none: two wheels ~75 kg m^2 plus axle-mounted
                                #   brake discs ~30 (range 70-130: Huo & Dai, Shock Vib. 2019, 2015465, Table 1
                                #   give I_wy = 84 kg m^2 for a 2200 kg CRH-type wheelset of r0 0.43 m, 72 scaled
                                #   by m r0^2 to this one; heavier discs more). Adds I / r0^2 = 520 kg to x
    half_wheelbase: 1.25        # [assumption] as power bogie
    wheel_radius: 0.46          # [assumption] as power bogie

suspension:
  primary:                      # per axle box spring (2 per wheelset)
    stiffness: {x: 1.10e8, y: 5.70e6, z: 1.25e6}     # [paper T.A3]
    damping: {x: 0.0, y: 9.8e3, z: 9.8e3}            # [paper T.A3] y, z; x [assumption] none given
    lateral_half_spacing: 1.0   # [assumption] d_ps, axle boxes 2.0 m apart
    frame_lever: 0.19           # [assumption] h_bgp: frame CG 0.65 m above rail, springs at axle height
  secondary:                    # per air spring (2 per bogie)
    stiffness: {x: 9.0e5, y: 5.70e6, z: 3.85e5}      # [paper T.A3] (y as printed; air springs are
                                                     #  usually ~2e5 N/m laterally: kept as printed)
    damping: {x: 0.0, y: 3.6e4, z: 3.6e4}            # [paper T.A3] y, z; x [assumption] (yaw dampers below)
    lateral_half_spacing: 1.0   # [assumption] d_ss
    carbody_lever: 0.80         # [assumption] h_cb: air-spring top 0.95 m above rail
    frame_lever: 0.15           # [assumption] h_bgs: air-spring seat 0.80 m above rail
  traction_rod:                 # one per bogie
    stiffness: 1.58e8           # [paper T.A3]
    damping: 0.0                # [assumption] bushing damping neglected
    carbody_lever: 1.20         # [assumption] h_trc: rod 0.55 m above rail
    frame_lever: 0.10           # [assumption] h_trb: rod 0.10 m below frame CG
  anti_roll_bar:
    stiffness: 2.0e6            # [assumption] k_ar, typical EMU anti-roll bar (N m/rad)
  yaw_damper:                   # two per bogie, linear equivalent
    damping: 2.5e5              # [assumption] below the blow-off point of CRH-type yaw dampers
    lateral_half_spacing: 1.35  # [assumption]

trainsets:                      # cars listed from the colliding end outward [paper 4.1]
  moving:
    cars:
      - {name: A1, type: cab_car}
      - {name: A2, type: intermediate_car}
      - {name: A3, type: intermediate_car}
      - {name: A4, type: cab_car, reversed: true}
  standing:
    cars:
      - {name: A1, type: cab_car}
      - {name: A2, type: intermediate_car}
      - {name: A3, type: intermediate_car}
      - {name: A4, type: cab_car, reversed: true}

track:                          # ballasted track, Chinese practice [ref docs/references.md 4.3]
  gauge: 1.435                  # [ref docs/references.md 2.4]
  rail_cant: 0.025              # 1:40 [ref docs/references.md 2.6]
  rail:                         # CHN60 [ref docs/references.md 4.3: Zhai, Wang, Lin, JSV 270 (2004)]
    youngs_modulus: 2.059e11
    vertical_inertia: 3.217e-5
    lateral_inertia: 5.24e-6
    mass_per_length: 60.64
  sleepers:
    mass: 237.0                 # whole sleeper [ref docs/references.md 4.3]
    spacing: 0.6                # [ref docs/references.md 4.3]
  pad:                          # per rail seat [ref docs/references.md 4.3: Zhai 2004; lateral Zhai 2009]
    vertical_stiffness: 6.5e7
    vertical_damping: 7.5e4
    lateral_stiffness: 2.94e7
    lateral_damping: 3.0e4
  ground:                       # per sleeper; ballast (2.4e8, 5.88e4) and subgrade (6.5e7, 3.1e4) in
    vertical_stiffness: 5.11e7  #   series [ref docs/references.md 4.3, series sum as in its note]
    vertical_damping: 2.03e4
    lateral_stiffness: 5.0e7    # ballast lateral [ref docs/references.md 4.3, tagged R]
    lateral_damping: 4.0e4
  margin_bays: 5                # [assumption] beam ends 3 m beyond the extreme wheel positions
  max_impact_speed: 13.333333333333334   # sizes the section (travel = this x end_time); the paper's
                                #   48 km/h, so the paper run is unchanged; TrainCrash-v0 with
                                #   scenario="random" raises it to its fastest speed
  min_half_wavelength_bays: 2.0 # Zhai's N_k = l / (2 l_s) [ref docs/references.md 4.2], 33 modes: the crash
                                #   indicators are as converged as with one bay (|dTCSS| 0.0018 against one bay at
                                #   a quarter step, set by the step), the spurious creep dissipation of the top rail
                                #   modes is 5x smaller, at 2/3 of the time (benchmarks/results.json "rail_modes");
                                #   the static rail deflection is 5 % below the beam-on-elastic-foundation value
                                #   (one bay: 0.7 %; tests/model/test_track.py). docs/model-notes.md "Track modes"

wheel_rail:
  wheel_profile: S1002CN        # Chinese high-speed wheel [ref docs/references.md 2.4]; = S1002 (a public S1002CN file equals S1002 within 0.004 mm) [ref tests/data/wheel_rail/README.md]
  rail_profile: 60N             # [assumption] the paper names CHN60 [ref docs/references.md 2.6], whose geometry is not public (our CHN60 is a widened UIC60 guess); 60N is the Chinese 60 kg/m head built from a public coordinate file; 1:40 cant. Not chosen for its conicity (0.022 at 3 mm, docs/VALIDATION.md)
  tread_type: worn              # S1002 is a worn-type tread: G = 3.86 R^-0.115 1e-8 [ref docs/references.md 2.3]
  flange_back_distance: 1.353   # Chinese EMU wheelset back-to-back, rolling circle 70 mm from the flange back [ref tests/data/wheel_rail/README.md]
  shear_modulus: 8.0e10         # [ref docs/references.md 3.3]
  poisson_ratio: 0.28           # [ref docs/references.md 3.3: Ye et al. 2022]
  polach:                       # OpenRails parametrisation at mu_0 = 0.35 [ref docs/references.md 3.3]
    friction: 0.35              # [ref docs/references.md 3.3: Ye et al. 2022]
    friction_ratio: 0.4         # [ref docs/references.md 3.3: OpenRails A = 0.4]
    friction_decay: 0.28        # [ref docs/references.md 3.3: OpenRails B = 1.6 mu_0 - 0.28 at mu_0 = 0.35]
    k_adhesion: 0.44            # [ref docs/references.md 3.3: OpenRails k_A = 2.8 mu_0 - 0.54]
    k_slip: 0.16                # [ref docs/references.md 3.3: OpenRails k_S = 1.2 mu_0 - 0.26]
  creep_regularisation_speed: 1.5   # [assumption] explicit stability: creep damping c = f/v_min on a wheelset of mass m
                                    #   needs c dt / m <= 1 with Zhai phi = 1/2 (2 is forward Euler's bound;
                                    #   integrators.stable_step_damped). The linearised Polach slope from the contact
                                    #   kernel (coupled lateral-roll, pack._creep_damping) at 3x the static load allows
                                    #   0.05 ms over v = 0.5 m/s, 0.16 ms over 1.5 m/s: the paper step of 0.1 ms is then
                                    #   inside the bound (0.5 m/s was not). Creep is regularised only below 1.5 m/s
                                    #   (standing train starting, the end of the collision): TCSS moved by < 5e-4 in the
                                    #   paper, shear and 3 mrad yaw cases. Fidelity fast raises v_min to what its step needs
  longitudinal_creep: true          # false only for momentum checks (no external longitudinal force)
  table_lateral_range: 0.025        # [assumption] flange contact and climb: 9 mm flange clearance at 1353 mm
                                    #   back-to-back; at 15 mm, 2 of 50 random extended designs clamped a
                                    #   climbing wheel to the edge (17.7 mm) while scored; at 25 mm none
  table_points: 501                 # [assumption] 0.1 mm steps
  table_roll_range: 0.02            # [assumption] covers 20 mm one-sided wheel lift (1.5 m contact base: 0.013 rad)
  table_roll_points: 9              # [assumption] 5 mrad steps; the gap is near-linear in roll
  table_yaw_range: 0.02             # [assumption] 1.1 deg relative to the track (bogie-limited yaw)
  table_yaw_points: 9               # [assumption] 5 mrad steps

devices:
  heading_coupler:
    height: 1.0                 # [assumption] coupler axis height (CRH-type 1000 mm)
    length: 1.9                 # [assumption] end plane to coupling face
    pivot_setback: 1.0          # [assumption] pivot 1.0 m behind the end plane (no vendor figure; EN 16019 leaves
                                #   it to the vehicle): the least setback for which the locked pair's bar,
                                #   2 (1.9 + 1.0) = 5.8 m, keeps 0.5 m at the full travel of the longest tube the
                                #   design spaces allow (2.5 m: pair travel 5.2 m)
    swing: &swing               # [assumption] docs/model.md 6 coupler geometry (Zhou et al.; VSD 56(9) 2018: max-angle,
                                #   plunger springs); no vendor figure found
      vertical_limit: 0.1047    # 6 deg: ~ +/-60 mm suspension travel over a 2 m bar plus vertical curves
      horizontal_limit: 0.2618  # 15 deg: a 25 m car on a 150 m curve turns its coupler ~5 deg, reverse curves ~10
      stop_stiffness: 1.0e8     # stiff swing stops (N m/rad)
      vertical_centring: 5.0e4  # support / plunger springs (N m/rad); far below the critical centring
      horizontal_centring: 5.0e4 #   L (F - k_rel L) / 2 ~ 1e6 N m/rad at 1.5 MN: a compressed bar rotates to its stop
      pivot_friction: 0.1       # [assumption] loaded steel spherical pivot: friction torque mu |F| r (the form of SKF's
                                #   spherical plain bearing catalogue, M = 0.5e-6 mu P d_m; steel/steel mu of the order
                                #   0.1, no coupler figure found). It holds a compressed bar up to a kink of about
                                #   2 mu r / L (12 mrad on the 1.7 m intermediate bar) at any force. Without it every
                                #   lead-car yaw of 1-3 mrad derailed (buckling of the compressed A1-A2 joint, whose
                                #   centring is 20x below the critical value); docs/VALIDATION.md 4.3
      pivot_radius: 0.1
    buffer: {stiffness: 1.00e7, stroke: 0.10, unloading_ratio: 0.5}   # [paper T.2]; ratio [assumption]
    collapse_tube: {force: 1.50e6, stroke: 1.30}                      # [paper T.2]
    transition_stiffness: 1.0e8 # [assumption] buffer limit to tube force over 5 mm
    rigid_stiffness: 1.0e9      # [assumption] solid block after the tube stroke
    shear_force: 1.55e6         # [paper T.2]
    overload: shear             # heading couplers shear off [paper 3.3]
    instability: {residual_ratio: 0.3, drop_stroke: 0.2, deflection_angle: 0.05}   # unused (shear) [assumption]
    carrier:                    # support under the shank: it holds a locked pair's kink (docs/model.md 6)
      distance: 1.0             # [assumption] carrier at the end plane, the pivot setback ahead of the pivot
                                #   (range 0.5-1.0 m: between the pivot and the headstock)
      clearance: 0.005          # [assumption] play between shank and carrier wear plate (range 0-0.015 m)
      stiffness: 1.0e8          # [assumption] order of magnitude only: a steel bracket taking its 445 kN over
                                #   ~4.5 mm (range 3e7-1e9 N/m)
      strength: 4.45e5          # [ref docs/references.md 5.5] 49 CFR 238.207: 100,000 lbf downward thrust
                                #   (range 2e5-1e6 N: a US minimum, no EMU figure)
      friction: 0.2             # [assumption] shank on a steel wear plate (range 0.1-0.3)
  intermediate_coupler:
    height: 1.0                 # [assumption]
    length: 0.25                # [assumption] car ends 0.5 m apart
    pivot_setback: 0.6          # [assumption] bar 2 (0.25 + 0.6) = 1.7 m keeps 1.09 m at the full 0.61 m travel
                                #   (buffer 0.06, transition, tube 0.34, drop 0.2); a 0.5 m bar would degenerate
    swing: *swing               # [assumption] as the heading coupler
    buffer: {stiffness: 1.33e7, stroke: 0.06, unloading_ratio: 0.5}   # [paper T.2]; ratio [assumption]
    collapse_tube: {force: 1.50e6, stroke: 0.34}                      # [paper T.2]
    transition_stiffness: 1.0e8 # [assumption]
    rigid_stiffness: 1.0e9      # [assumption]
    shear_force: 1.55e6         # [paper T.2]
    overload: instability       # paper studies both: instability and shear [paper 4.1]
    instability:                # [assumption] shape of Zhang et al. 2023 (paper Fig. 8 lost):
      residual_ratio: 0.3       #   force drops to 30 % of the overload force
      drop_stroke: 0.2          #   over 0.2 m
      deflection_angle: 0.05    #   buckled force 0.05 rad off the bar axis (within the 15 deg swing limit)
      buckling_side: misalignment   # towards the joint's actual kink; exactly aligned: seeded side
      imperfection_seed: 0
  anti_climber:
    height: 1.1                 # [assumption]
    protrusion: 0.5             # [assumption] faces meet when both heading couplers are fully stroked
    steady_force: 1.00e6        # [paper T.2]
    stroke: 0.50                # [paper T.2]
    contact_stiffness: 5.00e7   # [paper T.2]
    interlock_stiffness: 1.0e9  # [assumption] steel teeth: 1 mm elastic slip at 1 MN
    interlock_release_force: 1.0e6   # [assumption] tooth strength, of the order of the steady crush force
    plate_height: 0.3           # [assumption] toothed plates 300 mm high: no load across a larger vertical offset
  stops:
    stiffness: 1.00e7           # [paper T.2]
    secondary_lateral_clearance: 0.04   # [assumption]
    secondary_vertical_clearance: 0.06  # [assumption] bump stop: air spring compressed 60 mm below its static height
    secondary_vertical_extension_clearance: 0.06   # [assumption] lifting stop 60 mm above the static height
                                        #   (the air spring itself pushes only: no tension beyond its static deflection)
    primary_vertical_clearance: 0.04    # [assumption] primary bump stop
    primary_vertical_extension_clearance: 0.03     # [assumption] axle-box lifting stop: the coil spring
                                        #   (static deflection ~40 mm) would go slack at 40 mm; the stop picks the
                                        #   wheelset up before that

car_ends:
  youngs_modulus: 7.0e10        # [assumption] aluminium carbody
  poisson_ratio: 0.33           # [assumption] aluminium
  case_coefficient: 1.0         # [assumption] gamma (docs/model.md 5 default)
  peak_force: 3.0e6             # [assumption] P_max, above the 2 MN EN 12663 P-I proof load
  transition_crush: 0.05        # [assumption] x_t2 - x_t1
  friction: 0.3                 # [assumption] aluminium on aluminium, sliding car ends
  friction_regularisation_speed: 0.01   # [assumption] smooth stick-slip below 1 cm/s (no chatter)
  steady_ratio_max: 1.0         # [assumption] eta at most 1: the fits of Eq. 16-20 give eta = 1.30 for the
                                #   prismatic intermediate end at the 2-3 m/s it meets at (below their 10-40 m/s),
                                #   a plateau above P_max that thin-walled crush zones do not show (range 0.6-1.0)
  contact_damping_ratio: 0.2    # [assumption] damping of the contact's elastic branch (unloading, reloading):
                                #   the crushed structure rings down instead of chattering at ~65 Hz (range 0.05-0.5)
  cab:
    length: 1.0                 # [assumption] cab crush-zone length (range 0.6-1.5 m: the FRA CEM train-to-train
                                #   test crushed the front 0.9 m)
    survival_stiffness: 1.0e8   # [assumption] order of magnitude only: the survival structure takes another
                                #   P_max over 30 mm past the zone (range 3e7-1e9 N/m)
                                #   SV/SV_ref = (7.239 - 1.392) / 1.0 / 0.15 = 39 lies far beyond the
                                #   Eq. 19 fit; model.car_ends clamps it to SECTION_RATIO_MAX = 2 [assumption]
    volume_ratio: 0.1           # [assumption] thin-walled extrusions
    section_bottom_height: 0.6  # [assumption]
    front_section: {a: 0.57, b: 0.96, h: 0.91}   # [paper T.3]
    rear_section: {a: 1.23, b: 1.62, h: 2.54}    # [paper T.3]
  intermediate:
    length: 0.5                 # [assumption] (range 0.2-0.8 m)
    survival_stiffness: 1.0e8   # [assumption] as the cab end
    volume_ratio: 0.1           # [assumption]
    section_bottom_height: 0.6  # [assumption]
    section: {a: 1.08, b: 1.58, e: 1.15, h1: 0.81, h2: 1.15, h3: 0.91}   # [paper T.3]

scenario:
  impact_speed: 13.333333333333334   # 48 km/h [paper 4.1]
  initial_gap: 0.0              # [assumption] heading couplers touch at t = 0
  carbody_raise: 0.0            # studies: 0.02 ... 0.08 m [paper 4.1]; every moving carbody, over its bogies
  carbody_pitch: 0.0            # studies: -0.003 ... 0.003 rad [paper 4.1]; + lowers the end facing travel
  carbody_yaw: 0.0              # studies: -0.003 ... 0.003 rad [paper 4.1]; + turns that end to the left
  attitude: lead                # [assumption] pitch and yaw of the lead carbody about its CG: the attitude the
                                # colliding end meets, one kink (A1-A2, 13 mm/mrad); carbody: every carbody
                                # about its own CG (25 mm/mrad at every joint); trainset: one rigid body about
                                # the lead CG (77.5 mm/mrad at A4: on its stops from 1 mrad)
  end_time: 1.0                 # [assumption] ends earlier once the collision is over

integration:
  method: zhai                  # [ref docs/references.md 1.2] Zhai 1996
  time_step: 1.0e-4             # [ref docs/references.md 1.2]
  psi: 0.5                      # [ref docs/references.md 1.3]
  phi: 0.5                      # [ref docs/references.md 1.3] psi = phi = 1/2: second order
  output_rate: 2000.0           # [assumption]
  fidelity: paper               # paper: the whole model; fast: rigid track, its own larger step (multi-fidelity search)
  fast_step_fraction: 0.6       # [assumption] chosen by measurement: fast step = 0.6 x the stable step of the stiffest elastic element (Hertz on a
                                #   wheelset, 1.26 ms): 0.75 ms, 40 steps per 30 ms window. At 0.7 (0.88 ms) two designs
                                #   of the agreement sample moved by 0.6 and 0.9 TCSS, at 0.8 (1.0 ms) the shear case by
                                #   1.4; at 0.6 and below they agree with paper within 0.1 (benchmarks/README.md)
  early_stop: true              # stop once nothing has been absorbed and no wheel lifted further for quiet_time
  quiet_time: 0.1               # [assumption] longer than the slowest coupler/car-end load cycle seen
  longitudinal_only: false

tcss:                           # paper Eq. 24-25; limits from EN 15227 [ref docs/references.md 5.3]
  wheel_lift_limit_fraction: 0.75
  crush_limit: 0.05
  acceleration_limit: 49.03325  # 5 g
  acceleration_window: 0.03
  vehicles: both                # [assumption] docs/model.md 10: open. Paper: "vehicles in a trainset"; both identical
                                # trainsets are the design under test, and only both keeps the score blind to
                                # which trainset carries the offset (the standing one may be the one overridden).
                                # moving: the literal reading; docs/VALIDATION.md shows both sums
  crush_reading: per_vehicle    # [docs/model.md 7] each vehicle's own end: ends in series at one force, same type
                                # and law, so half the pair's approach each; approach: the whole approach for
                                # both vehicles (one crush counted twice, as a model lumping both ends reads it)

verdicts:                       # pass / fail besides the TCSS; a failed one is the run's failure status
  derailment_lift_fraction: 1.0 # [ref docs/references.md 5.3] the flange height itself: a wheel above it has
                                #   left the rail (EN 15227: each bogie keeps a wheelset on the track); 75 % is
                                #   the TCSS's own limit
  override_motion_limit: 0.1016 # [ref docs/references.md 5.5] 49 CFR 238.707(a): 4 in change of the ends'
                                #   vertical offset while they press on each other
  survival_space_limit: 0.05    # [ref docs/references.md 5.3] EN 15227: 50 mm length reduction
  deceleration_limit: 49.03325  # [ref docs/references.md 5.3] EN 15227: 5 g mean over the pulse (reported)

# Ranges of the [assumption]s that can move a result (docs/model.md, the open values):
# name: {field: dotted path (a list: values that share one assumption and move together), low,
# high, distribution (uniform | loguniform: in the logarithm, for values known to an order of
# magnitude), why, fixed (true: kept at the value above)}. The section sets no value of the model;
# an uncertainty study samples its entries that are not fixed, e.g.
# --set uncertainty.stop_lift_clearance.fixed=true keeps that one at 60 mm.
uncertainty:                    # ranges of the [assumption]s (docs/model.md, the open values)
  # ---- car bodies and bogies
  carbody_cg_height:
    field: [car_types.cab_car.carbody_cg_height, car_types.intermediate_car.carbody_cg_height]
    low: 1.70
    high: 1.90
    why: "no figure for this train: the spread we expect of high-speed EMU carbodies; 1.70 keeps the air-spring seats' rule at the worst corner of the suspension levers below"
  bogie_half_spacing:
    field: [car_types.cab_car.bogie_half_spacing, car_types.intermediate_car.bogie_half_spacing]
    low: 8.50
    high: 9.00
    why: "17.5 m bogie centres are our reading of CR400-type cars; 17-18 m about 25-27 m high-speed cars, no source"
  cab_nose_distance:
    field: car_types.cab_car.front_end.distance
    low: 13.5
    high: 14.5
    why: "the 27 m cab car and its nose ahead of the CG are assumed: +/-0.5 m, order of magnitude only"
  cab_rear_end_distance:
    field: car_types.cab_car.rear_end.distance
    low: 12.75
    high: 13.25
    why: "cab car length assumed: +/-0.25 m, order of magnitude only"
  intermediate_end_distance:
    field: [car_types.intermediate_car.front_end.distance, car_types.intermediate_car.rear_end.distance]
    low: 12.25
    high: 12.75
    why: "the 25 m intermediate car is assumed: +/-0.5 m over the car, order of magnitude only"
  motor_spin_inertia:
    field: bogie_types.power.wheelset.spin_inertia
    low: 110.0
    high: 250.0
    why: "the trailer's wheels and discs without a motor up to a ~10 kg m^2 rotor at gear ratio ~2.8 (the value's comment)"
  trailer_spin_inertia:
    field: bogie_types.trailer.wheelset.spin_inertia
    low: 70.0
    high: 130.0
    why: "Huo & Dai 2019's 84 kg m^2 scaled to this wheelset (72), heavier brake discs more (the value's comment)"
  half_wheelbase:
    field: [bogie_types.power.half_wheelbase, bogie_types.trailer.half_wheelbase]
    low: 1.20
    high: 1.35
    why: "2.5 m is our reading of CRH3/CR400 bogies; 2.4-2.7 m the spread we expect of high-speed bogies, no source"
  wheel_radius:
    field: [bogie_types.power.wheel_radius, bogie_types.trailer.wheel_radius]
    low: 0.43
    high: 0.46
    fixed: true
    why: "new 920 mm wheels down to about 860 mm worn (order of a usual wear limit, no figure for this train); fixed: each value builds its own contact tables"
  # ---- suspension
  primary_longitudinal_damping:
    field: suspension.primary.damping.x
    low: 0.0
    high: 1.0e4
    why: "none given; axle-box rubber damps little: order of magnitude only"
  primary_spring_half_spacing:
    field: suspension.primary.lateral_half_spacing
    low: 0.95
    high: 1.05
    why: "axle boxes about 2.0 m apart on standard-gauge bogies: +/-50 mm, order of magnitude only"
  primary_frame_lever:
    field: suspension.primary.frame_lever
    low: 0.15
    high: 0.21
    why: "frame CG 0.61-0.67 m above the rail over springs at axle height: order of magnitude only"
  secondary_longitudinal_damping:
    field: suspension.secondary.damping.x
    low: 0.0
    high: 1.0e4
    why: "none given besides the yaw dampers: order of magnitude only"
  secondary_spring_half_spacing:
    field: suspension.secondary.lateral_half_spacing
    low: 0.90
    high: 1.10
    why: "air springs about 2.0 m apart: +/-0.2 m, order of magnitude only"
  secondary_carbody_lever:
    field: suspension.secondary.carbody_lever
    low: 0.70
    high: 0.85
    why: "air-spring top 0.90-1.05 m above the rail: order of magnitude only"
  secondary_frame_lever:
    field: suspension.secondary.frame_lever
    low: 0.12
    high: 0.17
    why: "air-spring seat 0.77-0.82 m above the rail: order of magnitude only; the high end keeps the seats' rule with the CG range above"
  traction_rod_carbody_lever:
    field: suspension.traction_rod.carbody_lever
    low: 1.00
    high: 1.40
    why: "rod 0.35-0.75 m above the rail: order of magnitude only (it sets the bogie's pitch under braking)"
  traction_rod_frame_lever:
    field: suspension.traction_rod.frame_lever
    low: 0.0
    high: 0.20
    why: "rod at the frame CG to 0.2 m below it: order of magnitude only"
  anti_roll_bar_stiffness:
    field: suspension.anti_roll_bar.stiffness
    low: 1.0e6
    high: 4.0e6
    distribution: loguniform
    why: "typical EMU anti-roll bar, no figure for this train: order of magnitude only"
  yaw_damper_damping:
    field: suspension.yaw_damper.damping
    low: 1.0e5
    high: 5.0e5
    distribution: loguniform
    why: "linear equivalent below the blow-off point, no data sheet: order of magnitude only"
  yaw_damper_half_spacing:
    field: suspension.yaw_damper.lateral_half_spacing
    low: 1.20
    high: 1.45
    why: "dampers outside the frame, 2.4-2.9 m apart: order of magnitude only"
  # ---- couplers
  heading_coupler_height:
    field: devices.heading_coupler.height
    low: 0.95
    high: 1.05
    why: "1000 mm CRH-type coupler axis (our reading, no source at hand): +/-50 mm"
  intermediate_coupler_height:
    field: devices.intermediate_coupler.height
    low: 0.90
    high: 1.10
    why: "semi-permanent bars need not sit at the heading coupler's height: +/-0.1 m, order of magnitude only"
  heading_coupler_length:
    field: devices.heading_coupler.length
    low: 1.80
    high: 2.00
    fixed: true
    why: "with anti_climber_protrusion it sets when the anti-climbers meet (at full coupler stroke); fixed so that one gap is sampled once"
  intermediate_coupler_length:
    field: devices.intermediate_coupler.length
    low: 0.20
    high: 0.35
    why: "car ends 0.4-0.7 m apart: order of magnitude only"
  heading_pivot_setback:
    field: devices.heading_coupler.pivot_setback
    low: 0.70
    high: 1.50
    why: "no vendor figure (EN 16019 leaves it to the vehicle): order of magnitude only; a design with a tube over 2.2 m needs low >= its bar rule's least setback"
  intermediate_pivot_setback:
    field: devices.intermediate_coupler.pivot_setback
    low: 0.50
    high: 0.80
    why: "no vendor figure: order of magnitude only; 0.5 m keeps the bar rule at the short end of the coupler length and the long drop stroke"
  swing_vertical_limit:
    field: [devices.heading_coupler.swing.vertical_limit, devices.intermediate_coupler.swing.vertical_limit]
    low: 0.07
    high: 0.14
    why: "4-8 deg about +/-60 mm of suspension travel over a 2 m bar; no vendor figure"
  swing_horizontal_limit:
    field: [devices.heading_coupler.swing.horizontal_limit, devices.intermediate_coupler.swing.horizontal_limit]
    low: 0.17
    high: 0.35
    why: "10-20 deg: reverse curves need ~10 deg; no vendor figure"
  swing_stop_stiffness:
    field: [devices.heading_coupler.swing.stop_stiffness, devices.intermediate_coupler.swing.stop_stiffness]
    low: 3.0e7
    high: 3.0e8
    distribution: loguniform
    why: "stiff stops: order of magnitude only"
  vertical_centring:
    field: [devices.heading_coupler.swing.vertical_centring, devices.intermediate_coupler.swing.vertical_centring]
    low: 1.0e4
    high: 2.5e5
    distribution: loguniform
    why: "support springs, no figure: order of magnitude only (all far below the critical centring ~1e6 N m/rad)"
  horizontal_centring:
    field: [devices.heading_coupler.swing.horizontal_centring, devices.intermediate_coupler.swing.horizontal_centring]
    low: 1.0e4
    high: 2.5e5
    distribution: loguniform
    why: "plunger springs, no figure: order of magnitude only (all far below the critical centring ~1e6 N m/rad)"
  pivot_friction:
    field: [devices.heading_coupler.swing.pivot_friction, devices.intermediate_coupler.swing.pivot_friction]
    low: 0.0
    high: 0.2
    why: "steel/steel of the order 0.1, no coupler figure: from a lubricated pivot (0) to dry steel (0.2)"
  pivot_radius:
    field: [devices.heading_coupler.swing.pivot_radius, devices.intermediate_coupler.swing.pivot_radius]
    low: 0.06
    high: 0.15
    why: "spherical pivot of a 1.5 MN coupler: order of magnitude only"
  buffer_unloading_ratio:
    field: [devices.heading_coupler.buffer.unloading_ratio, devices.intermediate_coupler.buffer.unloading_ratio]
    low: 0.3
    high: 0.7
    why: "no draft-gear figure: a wide band about one half, order of magnitude only"
  transition_stiffness:
    field: [devices.heading_coupler.transition_stiffness, devices.intermediate_coupler.transition_stiffness]
    low: 3.0e7
    high: 3.0e8
    distribution: loguniform
    why: "buffer limit to tube force over 2-20 mm: order of magnitude only"
  rigid_stiffness:
    field: [devices.heading_coupler.rigid_stiffness, devices.intermediate_coupler.rigid_stiffness]
    low: 3.0e8
    high: 3.0e9
    distribution: loguniform
    why: "solid block after the tube: order of magnitude only; the low end keeps the rule rigid >= transition"
  instability_residual:
    field: devices.intermediate_coupler.instability.residual_ratio
    low: 0.1
    high: 0.5
    why: "the shape of Zhang et al. 2023 (paper Fig. 8 lost): order of magnitude only"
  instability_drop_stroke:
    field: devices.intermediate_coupler.instability.drop_stroke
    low: 0.1
    high: 0.4
    why: "as the residual: order of magnitude only"
  instability_deflection:
    field: devices.intermediate_coupler.instability.deflection_angle
    low: 0.02
    high: 0.10
    why: "as the residual: order of magnitude only; within the swing range's low end"
  carrier_distance:
    field: devices.heading_coupler.carrier.distance
    low: 0.5
    high: 1.0
    why: "between the pivot and the headstock (the value's comment)"
  carrier_clearance:
    field: devices.heading_coupler.carrier.clearance
    low: 0.0
    high: 0.015
    why: "play of a shank on its wear plate, no figure (the value's comment)"
  carrier_stiffness:
    field: devices.heading_coupler.carrier.stiffness
    low: 3.0e7
    high: 1.0e9
    distribution: loguniform
    why: "a steel bracket: order of magnitude only (the value's comment)"
  carrier_strength:
    field: devices.heading_coupler.carrier.strength
    low: 2.0e5
    high: 1.0e6
    distribution: loguniform
    why: "49 CFR 238.207's 445 kN is a US minimum, no EMU figure (the value's comment)"
  carrier_friction:
    field: devices.heading_coupler.carrier.friction
    low: 0.1
    high: 0.3
    why: "shank on a steel wear plate, lubricated to dry (the value's comment)"
  # ---- anti-climbers and stops
  anti_climber_height:
    field: devices.anti_climber.height
    low: 1.0
    high: 1.2
    why: "no figure: +/-0.1 m, order of magnitude only"
  anti_climber_protrusion:
    field: devices.anti_climber.protrusion
    low: 0.4
    high: 0.6
    why: "faces meet at full coupler stroke by design: +/-0.1 m of that gap, order of magnitude only"
  interlock_stiffness:
    field: devices.anti_climber.interlock_stiffness
    low: 3.0e8
    high: 3.0e9
    distribution: loguniform
    why: "steel teeth: order of magnitude only"
  interlock_release_force:
    field: devices.anti_climber.interlock_release_force
    low: 5.0e5
    high: 2.0e6
    distribution: loguniform
    why: "tooth strength of the order of the steady crush force: order of magnitude only"
  anti_climber_plate_height:
    field: devices.anti_climber.plate_height
    low: 0.2
    high: 0.4
    why: "no figure: order of magnitude only"
  stop_lateral_clearance:
    field: devices.stops.secondary_lateral_clearance
    low: 0.02
    high: 0.06
    why: "secondary lateral stop, no figure: order of magnitude only"
  stop_bump_clearance:
    field: devices.stops.secondary_vertical_clearance
    low: 0.03
    high: 0.08
    why: "air-spring compression to its bump stop, no figure: order of magnitude only"
  stop_lift_clearance:
    field: devices.stops.secondary_vertical_extension_clearance
    low: 0.04
    high: 0.12
    why: "air-spring lifting stop, no figure: order of magnitude only; 60 mm nominal, 80 and 120 mm compared in issue 24 (wheel lift 30 to 0 mm)"
  primary_bump_clearance:
    field: devices.stops.primary_vertical_clearance
    low: 0.02
    high: 0.05
    why: "primary bump stop, no figure: order of magnitude only"
  primary_lift_clearance:
    field: devices.stops.primary_vertical_extension_clearance
    low: 0.02
    high: 0.04
    why: "axle-box lifting stop: below the coil spring's ~40 mm static deflection (physical limit), no figure"
  # ---- car ends
  carbody_youngs_modulus:
    field: car_ends.youngs_modulus
    low: 6.8e10
    high: 7.2e10
    why: "aluminium alloys (a physical limit of the material)"
  carbody_poisson_ratio:
    field: car_ends.poisson_ratio
    low: 0.32
    high: 0.34
    why: "aluminium alloys (a physical limit of the material)"
  case_coefficient:
    field: car_ends.case_coefficient
    low: 0.5
    high: 2.0
    distribution: loguniform
    why: "gamma of Eq. 10, no value given: order of magnitude only"
  peak_force:
    field: car_ends.peak_force
    low: 2.0e6
    high: 4.0e6
    why: "P_max at or above the 2 MN EN 12663 P-I proof load; the high end order of magnitude only (2 vs 3 MN moves the TCSS by 4.65)"
  transition_crush:
    field: car_ends.transition_crush
    low: 0.02
    high: 0.10
    why: "x_t2 - x_t1, no value given: order of magnitude only"
  car_end_friction:
    field: car_ends.friction
    low: 0.2
    high: 0.5
    why: "dry metal on metal, no measured value for crushing car ends: order of magnitude only"
  steady_ratio_max:
    field: car_ends.steady_ratio_max
    low: 0.6
    high: 1.0
    why: "thin-walled crush zones plateau at or below P_max (the value's comment); no figure for these ends"
  contact_damping_ratio:
    field: car_ends.contact_damping_ratio
    low: 0.05
    high: 0.5
    why: "damping of a crushed structure's elastic branch: order of magnitude only (the value's comment)"
  cab_crush_length:
    field: car_ends.cab.length
    low: 0.6
    high: 1.5
    why: "the FRA CEM train-to-train test crushed the front 0.9 m (the value's comment); no figure for this cab"
  intermediate_crush_length:
    field: car_ends.intermediate.length
    low: 0.2
    high: 0.8
    why: "no figure: order of magnitude only (the value's comment)"
  survival_stiffness:
    field: [car_ends.cab.survival_stiffness, car_ends.intermediate.survival_stiffness]
    low: 3.0e7
    high: 1.0e9
    distribution: loguniform
    why: "another P_max over 3-100 mm past the zone: order of magnitude only (the value's comment)"
  volume_ratio:
    field: [car_ends.cab.volume_ratio, car_ends.intermediate.volume_ratio]
    low: 0.05
    high: 0.2
    distribution: loguniform
    why: "thin-walled extrusions, no figure for these sections: order of magnitude only"
  cab_section_height:
    field: car_ends.cab.section_bottom_height
    low: 0.4
    high: 0.8
    why: "no figure: +/-0.2 m, order of magnitude only"
  intermediate_section_height:
    field: car_ends.intermediate.section_bottom_height
    low: 0.4
    high: 0.8
    why: "no figure: +/-0.2 m, order of magnitude only"
