# The study of the paper's claims (auv-sil study, docs/replication.md) as a campaign:
# presets {paper, tuned} x rho_c {L/6 = 0.5 m, L/4 = 0.75 m}, and each preset's nominal MPC
# (d_bar = 0) at L/6, each on wave seeds 1..20 (a grid: every configuration flies every seed).
# `auv-sil study --seeds N` replaces the seeds' range by 1..N; `--t-max S` sets t_max_s.
preset: paper
seed: 0                      # unused by a grid; required of every spec
sampling: grid
variants:
  paper-L/6: {guidance.circle_of_acceptance_m: 0.5}
  paper-L/4: {guidance.circle_of_acceptance_m: 0.75}
  tuned-L/6: {preset: tuned, guidance.circle_of_acceptance_m: 0.5}
  tuned-L/4: {preset: tuned, guidance.circle_of_acceptance_m: 0.75}
  paper-nominal-L/6: {guidance.circle_of_acceptance_m: 0.5, mpc.d_bar: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
  tuned-nominal-L/6: {preset: tuned, guidance.circle_of_acceptance_m: 0.5,
                      mpc.d_bar: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
vary:
  waves.seed: {integers: [1, 20]}
criteria:                    # the paper's reported outcomes (docs/replication.md, the claims table)
  roll_max_abs_deg: {max: 12.5}
