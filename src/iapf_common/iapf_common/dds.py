"""DDS isolation: localhost-only discovery and a domain of the run's own, so parallel runs never meet; the
environment of a graph split across hosts (subnet discovery, static peers, UDP only).

``iapf_env`` (:func:`main`) gives a shell the isolation ``launch_graph`` gives its nodes, for nodes started by
hand: ``eval "$(iapf_env)"`` exports ``ROS_DOMAIN_ID`` (a domain no launcher or test run holds, claimed for as
long as that shell lives) and ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, and unsets ``ROS_LOCALHOST_ONLY``.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Mapping, MutableMapping, Optional, Sequence


def isolated_environment(domain_id: int, base: Optional[Mapping[str, str]] = None) -> dict[str, str]:
    """Environment variables for a child process that talks DDS only on this host, in ``domain_id``."""
    if not 0 <= domain_id <= 101:
        raise ValueError(f"ROS_DOMAIN_ID must be in 0..101 for localhost discovery, got {domain_id}")
    env = dict(os.environ if base is None else base)
    env.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


def network_environment(domain_id: int, static_peers: Sequence[str],
                        base: Optional[Mapping[str, str]] = None) -> dict[str, str]:
    """Environment for a child process that talks DDS across hosts, in ``domain_id``.

    Discovery on the attached subnets plus unicast to ``static_peers`` (the other hosts' addresses), and UDP as
    the only Fast DDS transport: processes on one machine (e.g. in separate network namespaces) would otherwise
    share memory and bypass the network.
    """
    if not 0 <= domain_id <= 232:
        raise ValueError(f"ROS_DOMAIN_ID must be in 0..232, got {domain_id}")
    env = dict(os.environ if base is None else base)
    env.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET",
               ROS_STATIC_PEERS=";".join(static_peers), FASTDDS_BUILTIN_TRANSPORTS="UDPv4")
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


def isolate_this_process(domain_id: int, env: Optional[MutableMapping[str, str]] = None) -> None:
    """Apply :func:`isolated_environment` to this process (before ``rclpy.init``)."""
    target = os.environ if env is None else env
    target.update(isolated_environment(domain_id, target))


class DomainClaim:
    """A ROS_DOMAIN_ID held exclusively by this process (an flock on a file per domain) until released.

    Parallel test runs and launchers on one host each claim a different domain, so they never hear each other.
    """

    def __init__(self, first: int = 1, last: int = 100, lock_dir: str = "/tmp"):
        import fcntl

        for domain_id in range(first, last + 1):
            handle = open(os.path.join(lock_dir, f"iapf_ros_domain_{domain_id}.lock"), "w")
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                handle.close()
                continue
            self.domain_id = domain_id
            self._handle = handle
            return
        raise RuntimeError(f"every ROS_DOMAIN_ID in {first}..{last} is claimed by another run on this host")

    def release(self) -> None:
        """Give the domain back (closing the file drops the lock)."""
        self._handle.close()


def shell_exports(domain_id: int) -> str:
    """The shell lines that give a shell :func:`isolated_environment`."""
    isolated_environment(domain_id, {})  # validates the domain
    return (f"export ROS_DOMAIN_ID={domain_id} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST\n"
            "unset ROS_LOCALHOST_ONLY\n")


def _hold_while_alive(claim: DomainClaim, shell_pid: int, poll_s: float = 2.0) -> None:
    """In a detached child: keep ``claim`` until the process ``shell_pid`` is gone."""
    if os.fork() != 0:
        return
    os.setsid()
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    try:
        while True:
            os.kill(shell_pid, 0)
            time.sleep(poll_s)
    except OSError:
        os._exit(0)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``iapf_env``: print the exports of an isolated ROS domain for ``eval`` in a shell."""
    parser = argparse.ArgumentParser(prog="iapf_env", description="Print the environment that isolates nodes "
                                     "started by hand as launch_graph isolates its graph: eval \"$(iapf_env)\"")
    parser.add_argument("--domain-id", type=int, default=None,
                        help="use this domain (default: one no launcher or test holds, claimed while the shell "
                             "that runs iapf_env lives)")
    args = parser.parse_args(argv)
    if args.domain_id is None:
        claim = DomainClaim()
        _hold_while_alive(claim, os.getppid())
        domain_id = claim.domain_id
    else:
        domain_id = args.domain_id
    try:
        sys.stdout.write(shell_exports(domain_id))
    except ValueError as error:
        print(f"iapf_env: error: {error}", file=sys.stderr)
        return 2
    return 0
