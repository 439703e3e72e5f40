name: tiny
geometry: {kind: box, size: [0.01, 0.01, 0.04]}
mesh: {element: tet4, size: 0.005}
material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000, rayleigh: {mass: 2.0, stiffness: 0.001}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
contacts:
  - {name: tip, region: {plane: {point: [0, 0, 0.04], normal: [0, 0, 1]}}}
  - {segments: {axis: z, from: 0.01, to: 0.03, count: 2, prefix: s}}
actuation: [{name: c0, surface: {group: chamber_0}}]
sensors: {imus: [{name: imu, at: [0.005, 0.01, 0.03]}], place: 2}
simulation: {dt: 0.001}
reduction: {energy: 0.999, max_order: 4, output: sensors}
