"""The project's benchmarks, one module per thing timed; what they measured is in docs/benchmarks.md.

`auv-sil bench` runs suite.run_benchmarks, which times in turn:
- mpc_step: the MPC step (data update and solve, as the node does it) on each QP backend and
  nominal, the QP's assembly alone, the step's scaling with N and Nu, and the same minimax
  problem in cvxpy as the baseline;
- condensed_step: the condensed QP's step (`mpc.formulation: condensed`) against the epigraph
  QP's on DAQP, over the same states;
- vehicle_mpc: the MPC step on the BlueROV2 Heavy's thrusters against the Naminow-D's box;
- observer_and_guidance: the disturbance observer's share of the step, one update of each
  guidance law;
- retune: a live change of the MPC's weights (the rebuild and the cold solve after it);
- plant: the plant's step;
- loop_pieces: the plain loop's pieces outside the MPC step (frames, guidance, waves, the plant's
  sample and its RK4, the divergence check), and the loop's time outside the step;
- real_time: the paper mission's real-time factor and peak memory, in the plain loop, the graph
  on one executor and the graph as processes;
- graph_floor: the floor under the graph, an empty round trip over three pub/sub hops.
`auv-sil bench --campaign` runs campaign_engine (the campaign engine on 1 and 2 workers).
Four run by themselves, each with its own options:
`python -m auv_sim.experiments.benchmarks.integration_step` (the plant's RK4 step, by
convergence), `python -m auv_sim.experiments.benchmarks.foxglove_overhead` (what the live
view costs the lockstep loop), `python -m auv_sim.experiments.benchmarks.navigation_step`
(the navigation filter per IMU sample, on time and with late fixes) and
`python -m auv_sim.experiments.benchmarks.loaded_processes` (`make loaded-runs`: runs as
processes one after another beside busy loops, each run's missing samples counted from its
outcome and from its bag). timing holds the
percentiles every timing benchmark reports.

Times are wall-clock on the machine at hand, and beside them, where the work runs in the timed
thread or process, its CPU time, which a machine shared with other work disturbs far less (a
preempted step shows in its wall time, p99 and max above all, not in its CPU time): compare
ratios measured in one run.
"""
