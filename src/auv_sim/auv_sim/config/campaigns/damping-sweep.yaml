# Is there a damping cliff? The tuned MPC flies plants whose every quadratic-damping derivative is
# 0.7 to 1.3 times its model's, waves on, seeds 1-20 each, everything else nominal: without an
# observer the MPC and the PID capsize below 0.9; with one (controller.observer) every run must
# complete within the paper's 12.5 deg of roll (docs/robustness.md).
# auv-sil campaign src/auv_sim/auv_sim/config/campaigns/damping-sweep.yaml --out campaigns/damping-sweep
preset: tuned
sampling: grid
seed: 0
t_max_s: 600
variants:
  minimax: {mpc.solver: daqp}
  minimax+observer: {mpc.solver: daqp, controller.observer.enabled: true}
  pid+observer: {controller.type: pid, controller.observer.enabled: true}
vary:
  plant.model_error.damping_scale: {choice: [0.7, 0.8, 0.9, 1.1, 1.3]}
  waves.seed: {integers: [1, 20]}
criteria:
  roll_max_abs_deg: {max: 12.5}
