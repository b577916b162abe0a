# A truth module for the plant only: the controllers' module (roboat_model/config/module.yaml) with
# its drag split into a linear and a quadratic part, Fossen's D(nu) = D_lin + D_quad |nu|.
#
#   ./scripts/roboat run --set plant.module_params_file=ros2_ws/src/roboat_sim/config/module_truth_example.yaml
#
# The three *_uu / *_vv / *_rr keys are read by roboat_sim.truth_model only; roboat_model (the
# controllers) refuses them, so give this file to the plant (--set plant.module_params_file), never
# as the team's --module-params. Units: SI. Body frame x forward, y left, z up (REP-103).
#
# Masses and geometry: as module.yaml (a 15 kg, 0.90 x 0.45 x 0.15 m box hull, 0.037 m draft).
mass_kg: 15.0
length_a_m: 0.90
width_b_m: 0.45
height_m: 0.15
thrust_max_n: 6.0
m11_kg: 16.5
m22_kg: 18.75
m33_kgm2: 1.58
#
# Quadratic (form) drag 0.5 rho C_d A of the hull's sections, rho = 1000 kg/m^3:
x_uu_ns2_per_m2: 6.7       # [N s^2/m^2] X_|u|u; bow section 0.45 x 0.037 = 0.0167 m^2, C_d ~ 0.8 (blunt box bow)
y_vv_ns2_per_m2: 20.0      # [N s^2/m^2] Y_|v|v; side section 0.90 x 0.037 = 0.0333 m^2, C_d ~ 1.2 (flat plate broadside)
n_rr_nms2_per_rad2: 0.46   # [N m s^2/rad^2] N_|r|r; strip theory on the side: 0.5 rho C_d T * 2 (a/2)^4 / 4 with T = 0.037 m
#
# Linear drag: what is left of module.yaml's linearised drag at the speed it was linearised at, so
# the truth's total drag equals the controllers' model there and differs away from it:
x_u_ns_per_m: 3.3          # [N s/m] 8.0 - 6.7 * 0.7 m/s; total 5.6 N at 0.7 m/s as the model, 20 N at 1.5 m/s (model 12 N),
                           #   so full surge thrust (12 N) gives 1.11 m/s instead of 1.5 m/s
y_v_ns_per_m: 6.0          # [N s/m] 14.0 - 20.0 * 0.4 m/s (module.yaml's sway linearisation speed)
n_r_nms_per_rad: 1.06      # [N m s/rad] 1.2 - 0.46 * 0.3 rad/s (a yaw rate of the pool scenarios' turns)
