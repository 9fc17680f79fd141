"""Peak resident memory of a command, for the benchmarks."""
import subprocess
import sys

_HELPER = ("import resource, subprocess, sys; p = subprocess.run(sys.argv[1:], "
           "stdout=subprocess.DEVNULL); print(resource.getrusage(resource.RUSAGE_CHILDREN)"
           ".ru_maxrss); sys.exit(p.returncode)")


def peak_mib(args):
    """Run a command (list of args, its stdout discarded) and return its peak
    resident memory in MiB: RUSAGE_CHILDREN of a fresh helper process, so
    earlier runs do not count."""
    out = subprocess.run([sys.executable, "-c", _HELPER, *args], capture_output=True, text=True)
    if out.returncode:
        raise RuntimeError(f"{' '.join(args)} failed:\n{out.stderr[-2000:]}")
    return int(out.stdout.split()[-1]) / 1024
