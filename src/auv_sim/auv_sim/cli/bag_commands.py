"""`auv-sil record`, `echo` and `bag info|play|recover`: the pip-only user's `ros2 bag record`,
`ros2 topic echo` and `ros2 bag info|play|reindex` (auv_sim.recording). Each checks what it
can (a topic's name, a count, a rate) before ROS starts, and turns a bag that cannot be read
or made into bad input (exit status 2) naming it.
"""

from auv_msgs_py.core.params import ConfigError
from auv_sim.cli.scenario_commands import bag_directory
from auv_sim.cli.statuses import EXIT_COMPLETE


def record_command(args):
    from auv_sim.recording.bag import BagError, BagWriter, namespace_data
    from auv_sim.recording.recorder import NODE_NAME
    from auv_sim.ros2_tools.bag import record
    from auv_sim.ros2_tools.topic import topic_name
    topics = [topic_name(topic, "TOPIC", NODE_NAME) for topic in args.topics]     # before the bag is made
    try:
        bag = BagWriter(bag_directory(args.bag), custom_data=namespace_data(args.namespace))
    except BagError as exc:
        raise ConfigError(f"--bag: {exc}") from exc
    return record(bag, topics, args.domain_id, args.namespace)


def echo_command(args):
    from auv_sim.ros2_tools.topic import ECHO_NODE, echo, topic_name
    topic = topic_name(args.topic, "TOPIC", ECHO_NODE)      # refused, as a count below one, before ROS starts
    if args.count is not None and args.count < 1:
        raise ConfigError(f"--count: expected at least 1, got {args.count}")
    return echo(topic, args.domain_id, args.count)


def bag_info_command(args):
    from auv_sim.recording.bag import BagError
    from auv_sim.ros2_tools.bag import format_info, summarize
    try:
        print(format_info(summarize(args.bag)))
    except BagError as exc:
        raise ConfigError(f"BAG: {exc}") from exc
    return EXIT_COMPLETE


def bag_play_command(args):
    from auv_sim.recording.bag import BagError
    from auv_sim.ros2_tools.bag import check_rate, play
    check_rate(args.rate)
    try:
        return play(args.bag, args.rate, args.topics, args.clock, args.domain_id, args.wait_for_subscribers)
    except BagError as exc:
        raise ConfigError(f"BAG: {exc}") from exc


def bag_recover_command(args):
    from auv_sim.recording.bag import BagError, recover
    try:
        kept, complete = recover(args.bag)
    except BagError as exc:
        raise ConfigError(str(exc)) from exc
    print(f"{args.bag}: {kept} messages" + (" (the file was complete already)" if complete else
                                             " of its complete chunks kept; the bag is complete again"))
    return EXIT_COMPLETE
