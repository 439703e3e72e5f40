# A small cantilever for the generated-code tests (tests/generated): two contact cases, two IMUs
# (rank 3 each, so r = 6 is observable). Generated at build time by proprio_generate().
name: tiny
geometry: {kind: box, size: [0.01, 0.01, 0.08]}
mesh: {element: tet4, size: 0.004}
material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000, rayleigh: {mass: 2.0, stiffness: 0.001}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
contacts:
  - {name: mid, region: {band: {axis: z, from: 0.035, to: 0.045}}}
  - {name: tip, region: {plane: {point: [0, 0, 0.08], normal: [0, 0, 1]}}}
sensors:
  imus:
    - {name: a, at: [0.005, 0.01, 0.04]}
    - {name: b, at: [0.0, 0.005, 0.08]}
simulation: {dt: 0.001}
reduction: {energy: 1.0, max_order: 6}
