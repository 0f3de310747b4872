"""Read rosbag2-layout MCAP bags (a bag directory or one ``.mcap`` file) without rclpy; recover unclosed ones.

Reads in file order with the streaming MCAP reader, so it needs neither the summary section nor the footer.
A file whose recording was not closed (the recorder crashed: the file ends after its last complete chunk
with a footer but no summary, see :mod:`iapf_bringup.bags.recorder`) and a file cut short anywhere (a partial copy,
a full disk) are read up to their last complete chunk, with a note per file naming :func:`recover_bag`.
Files that are not MCAP, MCAP files of another profile than ``ros2`` and channels that are not ``cdr`` raise
:class:`BagReadError` with a one-line message.

``bag_recover BAG [-o OUT]`` (``python -m iapf_bringup.bags.bag_reader``) rewrites such a bag into a closed one
(the ``mcap recover`` plus ``ros2 bag reindex`` of this stack): see :func:`recover_bag`.
"""
from __future__ import annotations

import argparse
import shutil
import struct
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator, Optional, Sequence

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from iapf_bringup.bags import mcap_layout as layout
from iapf_common.cli import EXIT_DATA, UsageError, run_command, writable_dir
from iapf_bringup.bags.recorder import BagWriteError, BagWriter

MCAP_MAGIC = b"\x89MCAP0\r\n"
RECOVER_COMMAND = "bag_recover"
RECOVER_HINT = f"; `{RECOVER_COMMAND} BAG` writes a closed copy"
"""Ends the note on a file that was not closed or is cut short."""
EXIT_ERROR = EXIT_DATA


class BagReadError(RuntimeError):
    """The bag is missing, unreadable, not MCAP, or not a ROS 2 (rosbag2 layout) bag."""


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: serialized CDR bytes and the sim time it was logged at."""

    topic: str
    type_name: str
    data: bytes
    log_time_ns: int
    schema_text: str


@dataclass
class BagInfo:
    """What a full read of a bag found."""

    path: Path
    files: list[Path]
    topic_types: dict[str, str] = field(default_factory=dict)
    offered_qos_profiles: dict[str, str] = field(default_factory=dict)
    message_counts: dict[str, int] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0
    truncated: list[str] = field(default_factory=list)
    rosbag2_metadata: list[dict] = field(default_factory=list)

    @property
    def message_count(self) -> int:
        return sum(self.message_counts.values())

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) * 1e-9


def bag_files(path: str | Path) -> list[Path]:
    """The ``.mcap`` files of a bag: the file itself, or a directory's files in ``metadata.yaml`` order."""
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise BagReadError(f"no such bag: {path}")
    metadata_file = path / layout.METADATA_FILE_NAME
    if metadata_file.is_file():
        try:
            info = yaml.safe_load(metadata_file.read_text())["rosbag2_bagfile_information"]
            names = list(info["relative_file_paths"])
        except (OSError, yaml.YAMLError, KeyError, TypeError) as error:
            raise BagReadError(f"bag {path}: unreadable {layout.METADATA_FILE_NAME}: {error}") from error
        files = [path / name for name in names]
        missing = [str(f) for f in files if not f.is_file()]
        if missing:
            raise BagReadError(f"bag {path}: files listed in {layout.METADATA_FILE_NAME} are missing: {missing}")
        return files
    files = sorted(path.glob("*.mcap"), key=lambda p: (len(p.name), p.name))
    if not files:
        raise BagReadError(f"bag {path}: directory holds no .mcap file")
    return files


def _check_header(path: Path, header: object) -> None:
    if not isinstance(header, Header):
        raise BagReadError(f"{path}: MCAP file does not start with a header record")
    if header.profile != layout.PROFILE:
        raise BagReadError(f"{path}: foreign MCAP file: profile {header.profile!r}, "
                           f"expected {layout.PROFILE!r} (a ROS 2 bag)")


def _records(path: Path, truncated: list[str]) -> Iterator[object]:
    """The records of one file; a read error past the header ends the file and is noted in ``truncated``."""
    try:
        stream = open(path, "rb")
    except OSError as error:
        raise BagReadError(f"cannot open bag file {path}: {error.strerror or error}") from error
    with stream:
        if stream.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise BagReadError(f"{path}: not an MCAP file (bad magic bytes)")
        stream.seek(0)
        records = StreamReader(stream, skip_magic=False).records
        try:
            _check_header(path, next(records))
        except (McapError, StopIteration, struct.error) as error:
            raise BagReadError(f"{path}: unreadable MCAP header: {error or 'file ends early'}") from error
        count = 0
        try:
            for record in records:
                count += isinstance(record, Message)
                if isinstance(record, Footer) and record.summary_start == 0:
                    truncated.append(f"{path.name}: not closed (no summary section: the recording ended without "
                                     f"closing the bag, e.g. a crash), complete up to its last chunk, {count} "
                                     f"messages{RECOVER_HINT}")
                yield record
        except (McapError, struct.error, ValueError, EOFError) as error:
            truncated.append(f"{path.name}: truncated or corrupt after {count} messages "
                             f"({type(error).__name__}: {error or 'file ends early'}){RECOVER_HINT}")


def _iter_file(path: Path, topics: Optional[set[str]], truncated: list[str],
               metadata: Optional[list[dict]] = None) -> Iterator[tuple[Channel, BagMessage]]:
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    for record in _records(path, truncated):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            if record.message_encoding != layout.MESSAGE_ENCODING:
                raise BagReadError(f"{path}: channel {record.topic} has message encoding "
                                   f"{record.message_encoding!r}, expected {layout.MESSAGE_ENCODING!r}")
            if record.schema_id not in schemas:
                raise BagReadError(f"{path}: channel {record.topic} refers to a missing schema")
            channels[record.id] = record
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                raise BagReadError(f"{path}: message on unknown channel {record.channel_id}")
            if topics is not None and channel.topic not in topics:
                continue
            schema = schemas[channel.schema_id]
            yield channel, BagMessage(channel.topic, schema.name, record.data, record.log_time,
                                      schema.data.decode(errors="replace"))
        elif isinstance(record, Metadata) and metadata is not None and record.name == layout.METADATA_RECORD_NAME:
            metadata.append(yaml.safe_load(record.metadata.get(layout.METADATA_RECORD_KEY, "")) or {})


def iter_bag(path: str | Path, topics: Optional[Iterable[str]] = None,
             truncated: Optional[list[str]] = None) -> Iterator[BagMessage]:
    """Messages of the bag in file order (recording order), optionally only ``topics``.

    Truncated files are read as far as possible; a note per such file is appended to ``truncated``.
    """
    wanted = None if topics is None else set(topics)
    notes = [] if truncated is None else truncated
    for file in bag_files(path):
        for _, message in _iter_file(file, wanted, notes):
            yield message


def inspect_bag(path: str | Path) -> BagInfo:
    """Read the whole bag once: topics, types, QoS, counts, time range, truncation notes."""
    info = BagInfo(Path(path), bag_files(path))
    first = True
    for file in info.files:
        for channel, message in _iter_file(file, None, info.truncated, info.rosbag2_metadata):
            info.topic_types[message.topic] = message.type_name
            info.offered_qos_profiles.setdefault(message.topic, channel.metadata.get("offered_qos_profiles", ""))
            info.message_counts[message.topic] = info.message_counts.get(message.topic, 0) + 1
            info.start_ns = message.log_time_ns if first else min(info.start_ns, message.log_time_ns)
            info.end_ns = message.log_time_ns if first else max(info.end_ns, message.log_time_ns)
            first = False
    return info


@dataclass
class RecoveryReport:
    """What :func:`recover_bag` wrote, and the notes on the source files (why they needed recovering)."""

    output: Path
    bag: layout.BagRecord
    source_notes: list[str]


def default_recovered_path(bag: str | Path) -> Path:
    """``<bag_dir>_recovered`` beside a bag directory, ``<stem>_recovered`` beside a single ``.mcap`` file."""
    bag = Path(bag)
    return bag.with_name(f"{bag.stem if bag.is_file() else bag.name}_recovered")


def recover_bag(bag: str | Path, output: Optional[str | Path] = None) -> RecoveryReport:
    """Rewrite every readable message of ``bag`` into a new, closed bag directory ``output``.

    One output file per source file, each with its chunk index, summary and ``rosbag2`` record, and the
    ``metadata.yaml`` (what ``mcap recover`` and ``ros2 bag reindex`` give together). Messages keep topic,
    type, stored definition, offered QoS, bytes and log time; publish time = log time and sequence numbers are
    renumbered, as the recorder writes them. Topics without a readable message are not listed. Raises
    BagReadError for unreadable or foreign bags, BagWriteError when ``output`` exists or cannot be written.
    """
    files = bag_files(bag)
    report = RecoveryReport(Path(output) if output else default_recovered_path(bag), layout.BagRecord(), [])
    definitions: dict[str, str] = {}
    writer = BagWriter(report.output, definition_of=definitions.__getitem__)
    try:
        for file in files:
            for channel, message in _iter_file(file, None, report.source_notes):
                definitions.setdefault(message.type_name, message.schema_text)
                writer.add_topic(message.topic, message.type_name, channel.metadata.get("offered_qos_profiles", ""))
                writer.write(message.topic, message.type_name, message.data, message.log_time_ns)
            writer.split()
        report.bag = writer.close()
    except BaseException:
        try:
            writer.close()
        finally:
            shutil.rmtree(report.output, ignore_errors=True)  # BagWriter created it (it refuses existing ones)
        raise
    return report


def run(argv: Optional[Sequence[str]] = None) -> int:
    """The ``bag_recover`` command: 0; 1 for an unusable bag or a failed write; 2 for a bad output path; 130
    on Ctrl-C."""
    return run_command("bag_recover", _main, argv)


def _main(argv: Optional[Sequence[str]]) -> int:
    parser = argparse.ArgumentParser(prog="bag_recover", description="Rewrite a bag whose recording was not "
                                     "closed (or a file cut short) into a closed bag with summary and metadata.yaml.")
    parser.add_argument("bag", help="bag directory or .mcap file")
    parser.add_argument("-o", "--output", default=None,
                        help="new bag directory (default: <bag>_recovered beside the bag; never overwritten)")
    args = parser.parse_args(argv)
    try:
        bag_files(args.bag)
        output = Path(args.output) if args.output else default_recovered_path(args.bag)
        if output.exists():
            raise UsageError(f"-o {output}: exists (a bag is never overwritten)")
        writable_dir(output.parent, "-o")
        report = recover_bag(args.bag, output)
    except (BagReadError, BagWriteError) as error:
        print(f"bag_recover: error: {error}", file=sys.stderr)
        return EXIT_ERROR
    for note in report.source_notes:
        print(f"bag_recover: {note.removesuffix(RECOVER_HINT)}", file=sys.stderr)
    print(f"bag_recover: wrote {report.bag.message_count} messages in {len(report.bag.files)} files to "
          f"{report.output}")
    return 0


def main() -> None:
    sys.exit(run())


if __name__ == "__main__":
    main()
