# Roboat module parameters (one homogeneous module; the paper's Definition 2).
# Units: SI. Body frame x forward, y left, z up (REP-103). Loaded by roboat_model.params.
#
# From the paper (section "Modular Robot Design" and "Simulations"):
mass_kg: 15.0              # [kg] "The vessel weighs around 15 kg"
length_a_m: 0.90           # [m] a: hull length, also the distance between the left/right (surge) thrusters in eq. AppliedForceMaxtrix
width_b_m: 0.45            # [m] b: hull width, also the distance between the anterior/rear (sway) thrusters
height_m: 0.15             # [m] hull depth (0.90 x 0.45 x 0.15 m); only used to reason about the values below
thrust_max_n: 6.0          # [N] every thruster within +-6 N (f_min = -6 N, f_max = 6 N)
#
# Not in the paper (identified in its ref. [WeiICRA2018] but not published). Chosen for a 15 kg,
# 0.90 x 0.45 x 0.15 m box hull. Draft: 15 kg / (1000 kg/m^3 * 0.90 m * 0.45 m) = 0.037 m.
m11_kg: 16.5               # [kg] surge mass = rigid mass + added mass; a slender, shallow box adds ~10 % in surge (X_udot ~ -0.1 m)
m22_kg: 18.75              # [kg] sway mass; the blunt 0.90 m side pushes more water: ~25 % added mass (Y_vdot ~ -0.25 m)
m33_kgm2: 1.58             # [kg m^2] yaw inertia; rigid box I_z = m (a^2 + b^2) / 12 = 1.27 kg m^2, plus ~25 % added inertia
x_u_ns_per_m: 8.0          # [N s/m] linear surge drag X_u; form + skin drag of the 0.45 x 0.037 m bow (~9.5 N at 1 m/s) linearised
                           #   near 0.7 m/s; full surge thrust (12 N) then gives 1.5 m/s, about this hull's displacement speed
y_v_ns_per_m: 14.0         # [N s/m] linear sway drag Y_v; twice the frontal area of surge with a blunter (Cd ~ 1.2) profile,
                           #   linearised at the lower sway speeds (~0.4 m/s)
n_r_nms_per_rad: 1.2       # [N m s/rad] linear yaw drag N_omega; strip theory on the sway drag, Y_v a^2 / 12 = 0.95, plus the
                           #   bow and stern ends; yaw time constant m33 / N_omega = 1.3 s, like sway (1.3 s) and surge (2.1 s)
