"""Generic MCAP bag writer in rosbag2's layout (see :mod:`iapf_bringup.bags.mcap_layout`), no rclpy.

``BagWriter`` takes already serialized CDR messages ``(topic, type_name, data, log_time_ns)`` and writes
``<bag_dir>/<name>_<i>.mcap`` files with zstd-compressed chunks plus ``<bag_dir>/metadata.yaml``, like
``ros2 bag record -s mcap --max-bag-size/--max-bag-duration``. Also holds the ``bag_recorder`` node's
parameter schema and topic selection.

Crash safety: every completed chunk is handed to the operating system at once (one ``write`` together with
an end-of-file trailer, see :class:`TrailedStream`), and :meth:`BagWriter.flush` closes the open chunk. Between
two writes each file is therefore a complete MCAP file without summary section, ending after its last complete
chunk with a Data End record, a Footer whose ``summary_start`` is 0 and the closing magic: a recorder killed at
any moment (SIGKILL, ``os._exit``) leaves files that standard MCAP readers read to the last complete chunk.
``close`` replaces the trailer by the summary, so a finished file is byte for byte what the MCAP writer writes.
"""
from __future__ import annotations

import re
import time
from pathlib import Path
from typing import IO, Callable, Mapping, Optional

from mcap.data_stream import RecordBuilder
from mcap.records import DataEnd, Footer
from mcap.writer import MCAP0_MAGIC, CompressionType, Writer

from iapf_common.parameters import ParameterSpec
from iapf_bringup.bags import mcap_layout as layout

RECORDER_PARAMETERS = [
    ParameterSpec("output_dir", "bags", "Directory the bag directory is created in (relative: to the "
                  "working directory).", live=False),
    ParameterSpec("bag_name", "", "Bag directory name; empty: rosbag2_YYYY_MM_DD-HH_MM_SS (ros2 bag record -o).",
                  live=False),
    ParameterSpec("topics", "", "Exact topic names to record, separated by spaces or commas; empty with an "
                  "empty topics_regex: every topic (ros2 bag record TOPICS / --all).", live=False),
    ParameterSpec("topics_regex", "", "Record topics fully matching this regular expression too "
                  "(ros2 bag record --regex).", live=False),
    ParameterSpec("exclude_regex", "", "Never record topics fully matching this regular expression "
                  "(ros2 bag record --exclude-regex).", live=False),
    ParameterSpec("max_bag_size_bytes", 0, "Start a new .mcap file once the current one reaches this size; "
                  "0: no size split (ros2 bag record --max-bag-size).", min_value=0, live=False),
    ParameterSpec("max_bag_duration_s", 0.0, "Start a new .mcap file once it spans this much sim time; "
                  "0: no duration split (ros2 bag record --max-bag-duration).", min_value=0.0, live=False),
    ParameterSpec("chunk_size_bytes", 1048576, "Uncompressed size at which an MCAP chunk is closed and "
                  "compressed (MCAP chunkSize).", min_value=1024, max_value=1 << 30, live=False),
    ParameterSpec("chunk_flush_period_s", 1.0, "Wall-clock period at which the open chunk is closed anyway, "
                  "bounding what a crash can lose; 0: only when full.", min_value=0.0, live=False),
    ParameterSpec("compression", "zstd", "Chunk compression (MCAP compression).", choices=["zstd", "none"], live=False),
    ParameterSpec("discovery_period_s", 0.5, "Wall-clock period of the topic discovery "
                  "(ros2 bag record --polling-interval).", min_value=0.01, max_value=60.0, live=False),
]


def _valid_regex(name: str) -> Callable[[Mapping], Optional[str]]:
    def rule(values: Mapping) -> Optional[str]:
        try:
            re.compile(values[name])
        except re.error as error:
            return f"{name}: not a regular expression ({error}): {values[name]!r}"
        return None
    return rule


def _split_needs_positive_chunk(values: Mapping) -> Optional[str]:
    size = values["max_bag_size_bytes"]
    if 0 < size < 1024:
        return f"max_bag_size_bytes: {size} is below rosbag2's MCAP minimum split size of 1024 bytes"
    return None


RECORDER_RULES = [_valid_regex("topics_regex"), _valid_regex("exclude_regex"), _split_needs_positive_chunk]


class BagWriteError(OSError):
    """The bag cannot be created or written (existing directory, unwritable path, full disk)."""


def default_bag_name(now_s: Optional[float] = None) -> str:
    """rosbag2's default bag directory name, ``rosbag2_YYYY_MM_DD-HH_MM_SS`` (local time)."""
    return time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S", time.localtime(now_s))


class TopicSelection:
    """Which topics to record: exact names or an include regex (none given: all), minus an exclude regex."""

    def __init__(self, topics: str = "", topics_regex: str = "", exclude_regex: str = "") -> None:
        self.names = frozenset(name for name in re.split(r"[\s,]+", topics) if name)
        self.include = re.compile(topics_regex) if topics_regex else None
        self.exclude = re.compile(exclude_regex) if exclude_regex else None

    def selects(self, topic: str) -> bool:
        if self.exclude is not None and self.exclude.fullmatch(topic):
            return False
        if not self.names and self.include is None:
            return True
        return topic in self.names or bool(self.include is not None and self.include.fullmatch(topic))


def open_for_writing(path: Path) -> IO[bytes]:
    """The default file opener of :class:`BagWriter` (exclusive create: never overwrite a bag)."""
    return open(path, "xb")


def _unfinished_trailer() -> bytes:
    builder = RecordBuilder()
    DataEnd(data_section_crc=0).write(builder)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(builder)
    return builder.end() + MCAP0_MAGIC


UNFINISHED_TRAILER = _unfinished_trailer()
"""What ends a file that is still being written: Data End (CRC 0: not available), Footer without summary, magic."""


class TrailedStream:
    """The stream the MCAP writer writes a file through: keeps the file a complete MCAP file at every flush.

    ``write`` collects the writer's records; ``flush`` writes them at the end of what is committed, followed by
    :data:`UNFINISHED_TRAILER`, in one write, and the next flush overwrites that trailer. ``close`` (after the
    writer's ``finish``) writes the rest without trailer and cuts the file there. ``stream`` must be seekable.
    """

    def __init__(self, stream: IO[bytes]) -> None:
        self._stream = stream
        self._committed = 0
        self._pending = bytearray()

    def write(self, data: bytes) -> int:
        self._pending += data
        return len(data)

    def tell(self) -> int:
        return self._committed + len(self._pending)

    def flush(self) -> None:
        if not self._pending:
            return
        self._stream.seek(self._committed)
        self._stream.write(bytes(self._pending) + UNFINISHED_TRAILER)
        self._stream.flush()
        self._committed += len(self._pending)
        self._pending.clear()

    def close(self) -> None:
        try:
            self._stream.seek(self._committed)
            self._stream.write(bytes(self._pending))
            self._stream.truncate()
        finally:
            self._stream.close()


class _OpenFile:
    """One ``.mcap`` file being written: the stream, the MCAP writer and its schema/channel ids."""

    def __init__(self, stream: TrailedStream, writer: Writer, record: layout.FileRecord) -> None:
        self.stream = stream
        self.writer = writer
        self.record = record
        self.schema_ids: dict[str, int] = {}
        self.channel_ids: dict[str, int] = {}
        self.sequence: dict[str, int] = {}


class BagWriter:
    """Writes serialized messages into a rosbag2-layout MCAP bag directory.

    ``definition_of(type_name)`` gives the ``ros2msg`` schema text (default: from the ``.msg`` files);
    ``opener(path)`` opens a new file for seekable binary writing (tests inject failing ones).
    """

    def __init__(
        self,
        bag_dir: str | Path,
        *,
        chunk_size_bytes: int = 1048576,
        compression: str = "zstd",
        max_bag_size_bytes: int = 0,
        max_bag_duration_s: float = 0.0,
        definition_of: Callable[[str], str] = layout.full_message_definition,
        opener: Callable[[Path], IO[bytes]] = open_for_writing,
    ) -> None:
        if compression not in ("zstd", "none"):
            raise ValueError(f"compression must be 'zstd' or 'none', got {compression!r}")
        self.bag_dir = Path(bag_dir)
        self.name = self.bag_dir.name
        self._chunk_size = int(chunk_size_bytes)
        self._compression = CompressionType.ZSTD if compression == "zstd" else CompressionType.NONE
        self._max_size = int(max_bag_size_bytes)
        self._max_duration_ns = int(round(max_bag_duration_s * 1e9))
        self._definition_of = definition_of
        self._opener = opener
        self._definitions: dict[str, str] = {}
        self._topics: dict[str, layout.TopicRecord] = {}
        self.bag = layout.BagRecord()
        self._file: Optional[_OpenFile] = None
        self.closed = False
        try:
            self.bag_dir.mkdir(parents=True, exist_ok=False)
        except FileExistsError as error:
            raise BagWriteError(f"bag directory {self.bag_dir} already exists; choose another name") from error
        except OSError as error:
            raise BagWriteError(f"cannot create bag directory {self.bag_dir}: {error}") from error

    @property
    def topics(self) -> dict[str, layout.TopicRecord]:
        return dict(self._topics)

    def add_topic(self, topic: str, type_name: str, offered_qos_profiles: str = "") -> None:
        """Declare a topic (its definition is resolved now; raises MessageDefinitionError if unknown)."""
        if topic in self._topics:
            if self._topics[topic].type_name != type_name:
                raise ValueError(f"topic {topic} already recorded as {self._topics[topic].type_name}, "
                                 f"not {type_name}")
            return
        if type_name not in self._definitions:
            self._definitions[type_name] = self._definition_of(type_name)
        self._topics[topic] = layout.TopicRecord(topic, type_name, offered_qos_profiles)
        self.bag.topics.append(self._topics[topic])

    def write(self, topic: str, type_name: str, data: bytes, log_time_ns: int) -> None:
        """Append one serialized message; declares the topic on first use. Raises BagWriteError on I/O errors."""
        if self.closed:
            raise BagWriteError(f"bag {self.bag_dir} is closed")
        self.add_topic(topic, type_name)
        log_time_ns = int(log_time_ns)
        try:
            current = self._file_for(log_time_ns)
            channel_id = self._channel_for(current, topic)
            sequence = current.sequence[topic] = current.sequence.get(topic, 0) + 1
            current.writer.add_message(channel_id, log_time_ns, bytes(data), log_time_ns, sequence)
            current.stream.flush()
        except OSError as error:
            raise BagWriteError(f"writing {topic} to {self.bag_dir} failed: {error}") from error
        self._count(current.record, log_time_ns)
        self._topics[topic].message_count += 1

    def flush(self) -> None:
        """Close and compress the open chunk and hand everything to the operating system."""
        if self._file is not None:
            try:
                self._file.writer.flush()
            except OSError as error:
                raise BagWriteError(f"flushing {self.bag_dir} failed: {error}") from error

    def split(self) -> None:
        """Finish the current file now; the next message starts a new one (what a size/duration split does)."""
        try:
            self._finish_file()
        except OSError as error:
            raise BagWriteError(f"finishing a file of {self.bag_dir} failed: {error}") from error

    def close(self) -> layout.BagRecord:
        """Finish the current file and write ``metadata.yaml``; returns the bag description."""
        if self.closed:
            return self.bag
        self.closed = True
        try:
            self._finish_file()
            (self.bag_dir / layout.METADATA_FILE_NAME).write_text(layout.metadata_yaml_text(self.bag))
        except OSError as error:
            raise BagWriteError(f"closing {self.bag_dir} failed: {error}") from error
        return self.bag

    def _file_for(self, log_time_ns: int) -> _OpenFile:
        current = self._file
        if current is not None and self._should_split(current, log_time_ns):
            self._finish_file()
            current = None
        if current is None:
            current = self._start_file()
        return current

    def _should_split(self, current: _OpenFile, log_time_ns: int) -> bool:
        if current.record.message_count == 0:
            return False
        too_big = self._max_size > 0 and current.stream.tell() >= self._max_size
        too_long = (self._max_duration_ns > 0
                    and log_time_ns - current.record.starting_time_ns >= self._max_duration_ns)
        return too_big or too_long

    def _start_file(self) -> _OpenFile:
        relative = f"{self.name}_{len(self.bag.files)}.mcap"
        stream = TrailedStream(self._opener(self.bag_dir / relative))
        writer = Writer(stream, chunk_size=self._chunk_size, compression=self._compression)
        writer.start(profile=layout.PROFILE, library="iapf_bringup.bags.recorder")
        record = layout.FileRecord(relative)
        self.bag.files.append(record)
        self._file = _OpenFile(stream, writer, record)
        stream.flush()  # the new file is a complete (empty) MCAP file from here on
        return self._file

    def _channel_for(self, current: _OpenFile, topic: str) -> int:
        if topic in current.channel_ids:
            return current.channel_ids[topic]
        info = self._topics[topic]
        if info.type_name not in current.schema_ids:
            current.schema_ids[info.type_name] = current.writer.register_schema(
                info.type_name, layout.SCHEMA_ENCODING, self._definitions[info.type_name].encode())
        current.channel_ids[topic] = current.writer.register_channel(
            topic, layout.MESSAGE_ENCODING, current.schema_ids[info.type_name],
            {"offered_qos_profiles": info.offered_qos_profiles, "topic_type_hash": info.type_description_hash})
        return current.channel_ids[topic]

    @staticmethod
    def _count(record: layout.FileRecord, log_time_ns: int) -> None:
        if record.message_count == 0:
            record.starting_time_ns, record.duration_ns = log_time_ns, 0
        else:
            end = max(record.starting_time_ns + record.duration_ns, log_time_ns)
            record.starting_time_ns = min(record.starting_time_ns, log_time_ns)
            record.duration_ns = end - record.starting_time_ns
        record.message_count += 1

    def _finish_file(self) -> None:
        current, self._file = self._file, None
        if current is None:
            return
        try:
            current.writer.add_metadata(layout.METADATA_RECORD_NAME, layout.metadata_record(self.bag))
            current.writer.finish()
        finally:
            current.stream.close()
