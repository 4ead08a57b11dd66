# A Schempp-Hirth Discus-like sailplane gliding between two points in least time
# (brach_ocp/aircraft/glider.py, docs/aircraft.md).
# Units: keys ending in _km are kilometres, _kg kilograms; speeds m/s.
title: "Sailplane glide, least time"
aircraft: sailplane
problem:
  start_km: [0, 1.0]        # range, height
  target_km: [5.0, 0.8]
  speed: 30                 # initial speed, level flight
  final_speed: 30           # null: free
  mass_kg: 450
methods:
  collocation: {intervals: 20, accuracy: 1.0e-9, tol: 1.0e-10}
  multiple_shooting: {intervals: 20, control_points: 3, accuracy: 1.0e-9, tol: 1.0e-10}
  indirect: {segments: 16}  # from the costates of the direct solution above (NLP multipliers)
output: results/sailplane
