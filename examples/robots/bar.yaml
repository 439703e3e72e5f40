# The thesis's silicone bar (chapter 4.1): a cylinder 0.15 m long, 0.01 m in diameter, clamped at
# z = 0, loaded by contact forces on 10 surface segments along its length. Keys: docs/robot-file.md.
name: bar
geometry: {kind: cylinder, length: 0.15, radius: 0.005}
mesh: {element: tet10, size: 0.004}
material:
  # Pa: a Dragon Skin 30-class silicone, as the PneuNet. First natural frequency 1.5 Hz, so the
  # demo's quasi-static loads (0.15 Hz band, docs/demo.md) are well below it.
  youngs_modulus: 6.0e5
  poisson_ratio: 0.45
  density: 1070                # kg/m^3
  rayleigh: {mass: 0.5, stiffness: 0.002}
fixed:
  - {plane: {point: [0, 0, 0], normal: [0, 0, 1]}}
contacts:
  - {segments: {axis: z, from: 0.0, to: 0.15, count: 10, prefix: seg}}
# The IMUs: `proprio place bar.yaml --count 3 --objective identification` (docs/math.md §11). On a
# cantilever every IMU distal to a load turns alike, so loads proximal to all IMUs differ only by
# scale: the earlier layout (z = 50, 100, 140 mm) could not tell seg0-seg3 apart (separation
# 0.000-0.016). With an IMU inside seg0 no pair of the 10 cases is below 0.5 (worst seg7 / seg8,
# 0.51); 4, 5 or 6 IMUs give 0.60, 0.71, 0.74 (docs/demo.md, "Which cases the IMUs tell apart").
# The sites are the surface nodes placement chose, in full: a rounded site can pick other plate
# nodes where two are equally near.
sensors:
  imus:
    - {name: imu0, at: [-0.000858947343225821, 0.0049256684278953765, 0.01477960700602925]}   # within seg0, next to the clamp
    - {name: imu1, at: [0.004698768772544516, 0.001709260665363977, 0.0523026315789474]}
    - {name: imu2, at: [0.0025244215326101884, -0.0043159351160199375, 0.14110365742768718]}   # near the tip
simulation: {dt: 0.001}
# max_order 9: one IMU measures a rigid rotation of its plate, 3 independent values, so 3 IMUs
# observe at most r = 9 (MATH.md §7, docs/math.md). The energy alone gives r = 6-8 for seg2..seg9;
# seg0 and seg1, near the clamp, are capped at 9 (99.4 %, 99.7 % of the Hankel energy).
reduction: {energy: 0.999, max_order: 9, output: positions}
