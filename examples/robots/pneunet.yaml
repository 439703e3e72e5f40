# One PneuNet segment (thesis chapter 4.2): a bending actuator with two pressure chambers above a
# strain-limiting base layer (-y side), clamped at its base z = 0; the free end z = length is the
# end effector (contact group `tip`). Geometry parameters and sketch: docs/robot-file.md.
name: pneunet
geometry:
  kind: pneunet
  length: 0.08           # m, along z
  width: 0.016           # m, along x
  height: 0.014          # m, along y, base layer included
  base_thickness: 0.004  # m, strain-limiting layer
  wall: 0.002            # m, cavity walls
  gap: 0.002             # m, slot between neighbouring ribs
  chambers: 2            # pressure chambers, one after the other along z
  ribs: 3                # inflatable ribs per chamber, joined by a channel
  channel_width: 0.004   # m, along x
  channel_height: 0.002  # m, along y, on top of the base layer
mesh: {element: tet10, size: 0.009}
material:
  # Pa. A Dragon Skin 30-class silicone (100 % modulus 0.59 MPa): with the 0-20 kPa chamber
  # pressures of the demo the tip moves ~7 % of the length at mean pressure, small enough for the
  # linear FEM (with EcoFlex, E ~ 1e5 Pa, 20 kPa would bend the tip by 85 % of its length).
  youngs_modulus: 6.0e5
  poisson_ratio: 0.45
  density: 1070                # kg/m^3
  rayleigh: {mass: 0.5, stiffness: 0.002}
fixed:
  - {plane: {point: [0, 0, 0], normal: [0, 0, 1]}}
contacts:
  - {name: tip, region: {plane: {point: [0, 0, 0.08], normal: [0, 0, 1]}}}
actuation:
  - {name: chamber0, surface: {group: chamber_0}}
  - {name: chamber1, surface: {group: chamber_1}}
sensors:
  imus:
    - {name: imu0, at: [0.008, 0.0, 0.04]}    # underside of the base layer, mid-length
    - {name: imu1, at: [0.008, 0.0, 0.075]}   # on the base layer, near the tip
    - {name: imu2, at: [0.008, 0.0, 0.02]}    # on the base layer, near the clamp
simulation: {dt: 0.001}
# max_order 9: three IMUs observe at most r = 9, 3 per IMU (MATH.md §7, docs/math.md); 99.78 %
# of the Hankel energy (the thesis's r = 6 with two IMUs keeps 99.3 % and doubles the demo's
# shape error, docs/demo.md).
reduction: {energy: 0.999, max_order: 9, output: positions}
