# Where the paper's figures come from (docs/authors-loop.md): the paper preset on
# the physical loop, then the ingredients of the authors' simulation (github.com/ijimoh200/
# MPC-for-6DoF-AUVs, Chapter7: MM_MPC_Conf.m, Naminow_AUV.m, solver_RK.m) added one at a time:
#   2  the velocity overwrite (sil.velocity_feedback: commanded), plant integrated as in the
#      paper preset (8 RK4 steps a sample); 2b the same with one RK4 step of Ts (solver_RK.m)
#   3a + the code's model (added-mass signs, heave sin(phi), Kpp |q|), 8 steps a sample;
#   3b the same with one RK4 step of Ts
#   4  + the joint minimisation over D (mpc.disturbance: joint_min), one RK4 step of Ts
#   5  the authors-code preset: all of the above plus the code's Q, R, d, |tau| <= 4000 and Ra
# and the tuned preset (6), each at rho_c = L/6 and L/4, on wave seeds 1..20 (a grid). Two
# single-ingredient checks at L/6: the code's model on the physical loop, and the authors-code
# preset without the overwrite, with Fossen's model, and with the paper's minimax. Every switch
# here reproduces the authors' simulation, not physics.
#   auv-sil campaign src/auv_sim/auv_sim/config/campaigns/authors-ablation.yaml --out ablation --workers 2
#   python -m auv_sim.experiments.ablation ablation --out docs/ablation
preset: paper
seed: 0                      # unused by a grid; required of every spec
sampling: grid
variants:
  1-paper-L/6: {guidance.circle_of_acceptance_m: 0.5}
  1-paper-L/4: {guidance.circle_of_acceptance_m: 0.75}
  2-overwrite-L/6: {guidance.circle_of_acceptance_m: 0.5, sil.velocity_feedback: commanded}
  2-overwrite-L/4: {guidance.circle_of_acceptance_m: 0.75, sil.velocity_feedback: commanded}
  2b-overwrite-one-step-L/6: {guidance.circle_of_acceptance_m: 0.5, sil.velocity_feedback: commanded,
                              plant.integration_step_s: 0.1}
  2b-overwrite-one-step-L/4: {guidance.circle_of_acceptance_m: 0.75, sil.velocity_feedback: commanded,
                              plant.integration_step_s: 0.1}
  3a-signs-L/6: {guidance.circle_of_acceptance_m: 0.5, sil.velocity_feedback: commanded,
                 vehicle.added_mass_sign: authors_code, vehicle.heave_restoring: authors_code,
                 vehicle.roll_damping: authors_code}
  3a-signs-L/4: {guidance.circle_of_acceptance_m: 0.75, sil.velocity_feedback: commanded,
                 vehicle.added_mass_sign: authors_code, vehicle.heave_restoring: authors_code,
                 vehicle.roll_damping: authors_code}
  3b-signs-one-step-L/6: {guidance.circle_of_acceptance_m: 0.5, sil.velocity_feedback: commanded,
                          plant.integration_step_s: 0.1, vehicle.added_mass_sign: authors_code,
                          vehicle.heave_restoring: authors_code, vehicle.roll_damping: authors_code}
  3b-signs-one-step-L/4: {guidance.circle_of_acceptance_m: 0.75, sil.velocity_feedback: commanded,
                          plant.integration_step_s: 0.1, vehicle.added_mass_sign: authors_code,
                          vehicle.heave_restoring: authors_code, vehicle.roll_damping: authors_code}
  4-joint-min-L/6: {guidance.circle_of_acceptance_m: 0.5, sil.velocity_feedback: commanded,
                    plant.integration_step_s: 0.1,
                    vehicle.added_mass_sign: authors_code, vehicle.heave_restoring: authors_code,
                    vehicle.roll_damping: authors_code, mpc.disturbance: joint_min}
  4-joint-min-L/4: {guidance.circle_of_acceptance_m: 0.75, sil.velocity_feedback: commanded,
                    plant.integration_step_s: 0.1,
                    vehicle.added_mass_sign: authors_code, vehicle.heave_restoring: authors_code,
                    vehicle.roll_damping: authors_code, mpc.disturbance: joint_min}
  # the code has one radius Ra for the LOS circle and the switching sphere: both change together
  5-authors-code-L/6: {preset: authors-code, guidance.circle_of_acceptance_m: 0.5,
                       guidance.sphere_of_acceptance_m: 0.5}
  5-authors-code-L/4: {preset: authors-code, guidance.circle_of_acceptance_m: 0.75,
                       guidance.sphere_of_acceptance_m: 0.75}
  6-tuned-L/6: {preset: tuned, guidance.circle_of_acceptance_m: 0.5}
  6-tuned-L/4: {preset: tuned, guidance.circle_of_acceptance_m: 0.75}
  x-signs-only-L/6: {guidance.circle_of_acceptance_m: 0.5, vehicle.added_mass_sign: authors_code,
                     vehicle.heave_restoring: authors_code, vehicle.roll_damping: authors_code}
  x-authors-code-measured-L/6: {preset: authors-code, guidance.circle_of_acceptance_m: 0.5,
                                guidance.sphere_of_acceptance_m: 0.5, sil.velocity_feedback: measured}
  # the authors-code preset with one ingredient taken back out at a time
  y-authors-code-fossen-model-L/6: {preset: authors-code, guidance.circle_of_acceptance_m: 0.5,
                                    guidance.sphere_of_acceptance_m: 0.5, vehicle.added_mass_sign: fossen,
                                    vehicle.heave_restoring: fossen, vehicle.roll_damping: fossen}
  y-authors-code-worst-case-L/6: {preset: authors-code, guidance.circle_of_acceptance_m: 0.5,
                                  guidance.sphere_of_acceptance_m: 0.5, mpc.disturbance: worst_case}
vary:
  waves.seed: {integers: [1, 20]}
criteria:                    # the paper's reported outcomes
  roll_max_abs_deg: {max: 12.5}
