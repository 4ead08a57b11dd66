# Bryson's minimum time to climb (Bryson, Desai & Hoffman, J. Aircraft 6(6), 1969; docs/aircraft.md).
# Units: keys ending in _deg are degrees, _km kilometres, _m metres, _kg kilograms; speeds m/s.
title: "Bryson's minimum time to climb"
aircraft: bryson
problem:
  h_initial_m: 0
  mach_initial: 0.38
  mass_initial_kg: 19050.8795
  h_final_km: 19.99488      # 65 600 ft
  mach_final: 1.0
  alpha_max_deg: 20         # |alpha| <= 20 deg (GPOPS/PSOPT); dymos uses 8 deg
methods:
  collocation: {intervals: 40, accuracy: 1.0e-6}
  # started from the collocation solution; lifted: the RK4 stages keep h >= 0 (docs/aircraft.md);
  # its 40 -> 160 ladder (refined where the error is) takes 10 s of a 2-core machine at load 4
  # and may exceed 50 s (the default time_limit) on a heavily loaded one, hence the larger budget
  multiple_shooting:
    {intervals: 40, control_points: 3, lifted: true, accuracy: 1.0e-6, time_limit: 300}
output: results/min_time_climb
