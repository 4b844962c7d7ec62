"""The exit statuses of `auv-sil`, each value written once, and what each means (EXIT_STATUSES:
`auv-sil --help` shows the short meanings, the documentation's outcome reference both)."""

import signal

EXIT_COMPLETE, EXIT_INCOMPLETE, EXIT_BAD_INPUT, EXIT_FAULTS = 0, 1, 2, 3
EXIT_SIGNAL_BASE = 128      # + the signal's number, as a shell reports a process a signal ended
# auv-sil campaign --audit: an audited row differed through the ROS graph. Not a value of its own:
# the status of a run's faults, whose entry in EXIT_STATUSES says both.
EXIT_AUDIT_FAILED = EXIT_FAULTS
# What each exit status means, (in short, in full).
EXIT_STATUSES = {
    EXIT_COMPLETE: ("mission complete, no fault", "a command other than run and simulate: done"),
    EXIT_FAULTS: ("mission complete with faults", "printed on the `faults` line; `campaign --audit`: an audited "
                  "row differed through the ROS graph"),
    EXIT_INCOMPLETE: ("mission not complete", "the JSON says why, under `failure`: t_max, a diverged or dead plant, "
                      "a stalled graph; a graph that failed before its first samples leaves `mission_complete: "
                      "false`, `failure` and the faults counted by then; `param`: the node did not answer on "
                      "the domain within --timeout"),
    EXIT_BAD_INPUT: ("bad input", "a message naming the field or path and the value, never a traceback; `param`: "
                     "an unknown parameter, a value not of its type, or the node refused it (its reason printed)"),
    EXIT_SIGNAL_BASE + signal.SIGINT: ("stopped by SIGINT", "Ctrl-C: the graph stopped in order, the bag "
                                       "finalized, the report written; a campaign keeps its finished batches"),
    EXIT_SIGNAL_BASE + signal.SIGTERM: ("stopped by SIGTERM", "as SIGINT"),
    EXIT_SIGNAL_BASE + signal.SIGHUP: ("stopped by SIGHUP", "as SIGINT"),
    EXIT_SIGNAL_BASE + signal.SIGPIPE: ("output closed", "the reader of the output went away (`| head`): "
                                        "the command stopped there, as a tool SIGPIPE ends"),
}


def worst_status(statuses):
    """The most severe of several runs' exit statuses: a signal, then incomplete, then faults, then complete."""
    rank = {EXIT_COMPLETE: 0, EXIT_FAULTS: 1, EXIT_INCOMPLETE: 2}
    return max(statuses, key=lambda status: rank.get(status, 3))


def exit_status(log):
    """The exit status a run's log calls for: 128 + the signal that stopped it, else incomplete,
    else faults or complete."""
    if log.stopped_by is not None:
        return EXIT_SIGNAL_BASE + log.stopped_by
    if not log.complete:
        return EXIT_INCOMPLETE
    return EXIT_FAULTS if log.faults.total else EXIT_COMPLETE
