"""The peak memory the benchmarks report: one reading, for the bench's runs and a campaign's workers."""


def peak_rss_mib():
    """This process's peak resident set size since it started its program [MiB]: Linux's VmHWM.

    Not getrusage's ru_maxrss: Linux keeps that across exec, so a process started by fork and exec
    reports its parent's size at the fork if that was larger (a campaign worker gave its driver's
    250 MiB against its own 62; every run of `auv-sil bench` gave the bench's 131 MiB)."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0        # the kernel gives kB (KiB)
    raise OSError("/proc/self/status has no VmHWM line")
