"""``bag_to_rrd BAG [-o OUT.rrd]``: convert a recorded bag to a Rerun ``.rrd`` with the live bridge's mapping.

Messages are decoded with ``mcap_ros2`` from the definition text stored in the bag (no rclpy, no message
packages needed), fed to :class:`iapf_bringup.bags.rerun_mapping.RerunMapper` at their log (sim) times, and saved
with the :func:`~iapf_bringup.bags.rerun_mapping.blueprint` layout. Headless: nothing is spawned. A bag whose recording
was not closed (crash) or that is cut short is converted as far as it is readable, after a ``warning:`` line per
such file naming the recovery command (:func:`iapf_bringup.bags.bag_reader.recover_bag`).
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence

import rerun as rr
from mcap_ros2._dynamic import generate_dynamic

from iapf_common.cli import EXIT_DATA, run_command, writable_file
from iapf_common.parameters import load_ros_params_file, validate
from iapf_common.paths import config_file
from iapf_bringup.bags.bag_reader import BagReadError, bag_files, iter_bag
from iapf_bringup.bags.rerun_mapping import MAPPING_PARAMETERS, TOPIC_TYPES, RerunMapper, blueprint, planner_parameters

APPLICATION_ID = "iapf_navigation"
EXIT_ERROR = EXIT_DATA


@dataclass
class ConversionReport:
    """What a conversion wrote."""

    rrd_path: Path
    logged: int = 0
    skipped_topics: set[str] = field(default_factory=set)
    truncated: list[str] = field(default_factory=list)


def mapping_parameters(params_file: Optional[Path] = None) -> dict[str, Any]:
    """The mapping parameters of ``config/rerun_bridge.yaml`` (or ``params_file``), validated."""
    path = params_file or config_file("rerun_bridge.yaml", "iapf_bringup")
    values = load_ros_params_file(path, "rerun_bridge")
    return validate(MAPPING_PARAMETERS, values, allow_unknown=True)


def default_rrd_path(bag: str | Path) -> Path:
    """``<bag_dir>/<bag_name>.rrd`` for a bag directory, ``<file>.rrd`` beside a single .mcap file."""
    bag = Path(bag)
    return bag / f"{bag.name}.rrd" if bag.is_dir() else bag.with_suffix(".rrd")


def convert(bag: str | Path, rrd_path: Optional[str | Path] = None,
            params: Optional[Mapping[str, Any]] = None,
            on_message: Callable[[], None] = lambda: None) -> ConversionReport:
    """Write the ``.rrd`` of ``bag``; raises BagReadError for unreadable or foreign bags. ``on_message`` is
    called after each message read (a progress bar)."""
    bag_files(bag)
    report = ConversionReport(Path(rrd_path) if rrd_path else default_rrd_path(bag))
    report.rrd_path.parent.mkdir(parents=True, exist_ok=True)
    recording = rr.RecordingStream(APPLICATION_ID)
    recording.save(str(report.rrd_path), default_blueprint=blueprint())
    mapper = RerunMapper(recording, params if params is not None else mapping_parameters(), planner_parameters())
    decoders: dict[str, Callable[[bytes], Any]] = {}
    try:
        for message in iter_bag(bag, sorted(TOPIC_TYPES), report.truncated):
            decode = decoders.get(message.type_name)
            if decode is None:
                decode = decoders[message.type_name] = generate_dynamic(message.type_name,
                                                                         message.schema_text)[message.type_name]
            if mapper.handle(message.topic, decode(message.data), message.log_time_ns):
                report.logged += 1
            else:
                report.skipped_topics.add(message.topic)
            on_message()
    finally:
        recording.flush()
        recording.disconnect()
    return report


def how_to_open(bag: str | Path, rrd_path: str | Path) -> str:
    """The lines ``make demo`` prints: where the bag and the .rrd are and how to look at them."""
    return "\n".join([
        f"bag:  {bag}   (ros2 bag info {bag}; bag_play {bag} --clock; Foxglove: open the .mcap files)",
        f"rrd:  {rrd_path}   (open with: rerun {rrd_path})",
    ])


def _main(argv: Optional[Sequence[str]]) -> int:
    from tqdm import tqdm

    parser = argparse.ArgumentParser(prog="bag_to_rrd", description="Convert a recorded bag to a Rerun .rrd.")
    parser.add_argument("bag", help="bag directory or .mcap file")
    parser.add_argument("-o", "--output", default=None, help="output .rrd (default: <bag>/<bag name>.rrd)")
    parser.add_argument("--params-file", default=None, type=Path,
                        help="ROS params file with a rerun_bridge section (default config/rerun_bridge.yaml)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (none on a non-tty either)")
    args = parser.parse_args(argv)
    try:
        bag_files(args.bag)
        params = mapping_parameters(args.params_file)
        output = writable_file(args.output or default_rrd_path(args.bag), "-o")  # before the conversion
        with tqdm(unit="msg", desc="bag_to_rrd", file=sys.stderr, disable=True if args.no_progress else None) as bar:
            report = convert(args.bag, output, params, on_message=bar.update)
    except BagReadError as error:
        print(f"bag_to_rrd: error: {error}", file=sys.stderr)
        return EXIT_ERROR
    for note in report.truncated:
        print(f"bag_to_rrd: warning: {note}; converted what is readable", file=sys.stderr)
    print(f"bag_to_rrd: logged {report.logged} messages to {report.rrd_path}")
    print(how_to_open(args.bag, report.rrd_path))
    return 0


def run(argv: Optional[Sequence[str]] = None) -> int:
    """The ``bag_to_rrd`` command: 0; 1 for an unusable bag; 2 for a bad option, params file or output path;
    130 on Ctrl-C."""
    return run_command("bag_to_rrd", _main, argv)


def main() -> None:
    sys.exit(run())

if __name__ == "__main__":
    main()
