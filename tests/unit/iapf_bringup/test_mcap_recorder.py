"""BagWriter / bag_reader round trips, checked with independent readers (mcap, mcap_ros2, Rerun's MCAP reader);
a recording process killed mid-run, its files read by standard tooling, recovered, converted and played."""
import errno
import io
import os
import signal
import struct
import subprocess
import sys
import textwrap

import pytest
import yaml
from mcap.reader import NonSeekingReader, make_reader
from mcap.writer import Writer
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.reader import read_ros2_messages

from iapf_bringup.bags import mcap_layout as layout
from iapf_bringup.bags.bag_reader import (RECOVER_COMMAND, RECOVER_HINT, BagReadError, bag_files, inspect_bag, iter_bag,
                                     recover_bag, run as recover_run)
from iapf_bringup.bags.recorder import BagWriteError, BagWriter, TopicSelection, TrailedStream

MAGIC = b"\x89MCAP0\r\n"

SCAN = "sensor_msgs/msg/LaserScan"
TWIST = "geometry_msgs/msg/Twist"


def encoder(type_name):
    return serialize_dynamic(type_name, layout.full_message_definition(type_name))[type_name]


def scan_bytes(i):
    return encoder(SCAN)({"header": {"stamp": {"sec": i, "nanosec": 0}, "frame_id": "laser"},
                          "angle_min": -1.0, "angle_max": 1.0, "angle_increment": 0.5, "range_min": 0.1,
                          "range_max": 10.0, "ranges": [float(i)] * 5})


def twist_bytes(v):
    return encoder(TWIST)({"linear": {"x": v, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": -v}})


def write_bag(bag_dir, count=40, **options):
    writer = BagWriter(bag_dir, **options)
    qos = layout.qos_profiles_yaml([layout.QosProfile(reliability="best_effort")])
    writer.add_topic("/scan", SCAN, qos)
    for i in range(count):
        writer.write("/scan", SCAN, scan_bytes(i), 1_000_000_000 + i * 100_000_000)
        writer.write("/cmd_vel", TWIST, twist_bytes(0.01 * i), 1_000_000_000 + i * 100_000_000 + 5)
    return writer.close()


def test_round_trip_decodes_with_mcap_ros2_from_the_stored_definitions(tmp_path):
    bag = write_bag(tmp_path / "run", chunk_size_bytes=4096)
    assert bag.message_count == 80
    messages = list(read_ros2_messages(str(tmp_path / "run" / "run_0.mcap")))
    scans = [m for m in messages if m.channel.topic == "/scan"]
    twists = [m for m in messages if m.channel.topic == "/cmd_vel"]
    assert len(scans) == len(twists) == 40
    assert scans[7].ros_msg.ranges == pytest.approx([7.0] * 5)
    assert scans[7].ros_msg.header.frame_id == "laser"
    assert twists[10].ros_msg.linear.x == pytest.approx(0.1)
    assert [m.log_time_ns for m in scans] == [1_000_000_000 + i * 100_000_000 for i in range(40)]
    assert scans[0].schema.name == SCAN and scans[0].schema.encoding == "ros2msg"


def test_file_layout_profile_chunks_channel_metadata_and_rosbag2_record(tmp_path):
    write_bag(tmp_path / "run", chunk_size_bytes=4096)
    with open(tmp_path / "run" / "run_0.mcap", "rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert len(summary.chunk_indexes) > 1
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
        channels = {c.topic: c for c in summary.channels.values()}
        assert {c.message_encoding for c in channels.values()} == {"cdr"}
        assert yaml.safe_load(channels["/scan"].metadata["offered_qos_profiles"])[0]["reliability"] == "best_effort"
        (record,) = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
    info = yaml.safe_load(record.metadata["serialized_metadata"])
    assert info["message_count"] == 80
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]} == \
        {"/scan": 40, "/cmd_vel": 40}
    on_disk = yaml.safe_load((tmp_path / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert on_disk["files"][0]["message_count"] == 80
    assert on_disk["starting_time"]["nanoseconds_since_epoch"] == 1_000_000_000
    assert on_disk["duration"]["nanoseconds"] == 39 * 100_000_000 + 5


def test_rerun_mcap_reader_reads_the_bag(tmp_path):
    from rerun.chunk import McapReader

    write_bag(tmp_path / "run")
    info = McapReader(str(tmp_path / "run" / "run_0.mcap")).info()
    assert info.profile == "ros2"
    assert info.message_count == 80
    assert sorted(c.topic for c in info.channels) == ["/cmd_vel", "/scan"]


def test_split_by_size_and_by_duration(tmp_path):
    by_size = write_bag(tmp_path / "size", chunk_size_bytes=1024, max_bag_size_bytes=2048)
    assert len(by_size.files) >= 2
    assert [len(list(read_ros2_messages(str(tmp_path / "size" / f.path)))) for f in by_size.files] == \
        [f.message_count for f in by_size.files]
    assert [f.path for f in by_size.files] == [f"size_{i}.mcap" for i in range(len(by_size.files))]
    assert sum(f.message_count for f in by_size.files) == 80
    by_time = write_bag(tmp_path / "time", max_bag_duration_s=1.0)
    assert [f.message_count for f in by_time.files] == [20, 20, 20, 20]
    messages = list(iter_bag(tmp_path / "time"))
    assert len(messages) == 80
    assert [m.log_time_ns for m in messages] == sorted(m.log_time_ns for m in messages)
    assert bag_files(tmp_path / "time") == [tmp_path / "time" / f"time_{i}.mcap" for i in range(4)]


def test_truncated_file_is_read_up_to_the_last_complete_chunk(tmp_path):
    write_bag(tmp_path / "run", count=200, chunk_size_bytes=2048)
    path = tmp_path / "run" / "run_0.mcap"
    with open(path, "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    assert len(chunks) >= 4
    cut = chunks[len(chunks) // 2]
    complete = chunks[:len(chunks) // 2]
    path.write_bytes(path.read_bytes()[:cut.chunk_start_offset + cut.chunk_length // 2])
    notes = []
    messages = list(iter_bag(path, truncated=notes))
    all_times = sorted(1_000_000_000 + i * 100_000_000 + d for i in range(200) for d in (0, 5))
    last_complete_ns = max(c.message_end_time for c in complete)
    assert [m.log_time_ns for m in messages] == [t for t in all_times if t <= last_complete_ns]
    assert len(notes) == 1 and "run_0.mcap: truncated or corrupt after" in notes[0] and RECOVER_COMMAND in notes[0]
    info = inspect_bag(path)
    assert info.message_count == len(messages) and info.truncated
    report = recover_bag(path)
    assert report.output == tmp_path / "run" / "run_0_recovered" and report.source_notes == notes
    recovered = report.output / "run_0_recovered_0.mcap"
    with open(recovered, "rb") as stream:
        assert make_reader(stream).get_summary().statistics.message_count == len(messages)
    assert [m.log_time_ns for m in read_ros2_messages(str(recovered))] == [m.log_time_ns for m in messages]
    assert [m.data for m in iter_bag(report.output)] == [m.data for m in messages]


def test_every_flush_leaves_a_complete_mcap_file_without_summary(tmp_path):
    writer = BagWriter(tmp_path / "run", chunk_size_bytes=4096)
    path = tmp_path / "run" / "run_0.mcap"
    for i in range(120):
        writer.write("/scan", SCAN, scan_bytes(i), i * 1_000_000)
        if i % 30 == 29:
            writer.flush()
            on_disk = io.BytesIO(path.read_bytes())  # what a crash now would leave
            assert make_reader(on_disk).get_summary() is None
            on_disk.seek(0)
            reader = NonSeekingReader(on_disk, validate_crcs=True, decoder_factories=[DecoderFactory()])
            ranges = [m.decoded_message.ranges[0] for m in reader.iter_decoded_messages()]
            assert ranges == [float(k) for k in range(i + 1)]
    writer.close()
    with open(path, "rb") as stream:
        assert make_reader(stream).get_summary().statistics.message_count == 120


def test_a_trailed_stream_ends_with_exactly_the_bytes_of_the_mcap_writer(tmp_path):
    def write(stream):
        writer = Writer(stream, chunk_size=1024)
        writer.start(profile="ros2", library="test")
        channel = writer.register_channel("/scan", "cdr", writer.register_schema(SCAN, "ros2msg", b"text"))
        for i in range(50):
            writer.add_message(channel, i, scan_bytes(i), i, i)
            stream.flush()
        writer.add_metadata("rosbag2", {"serialized_metadata": "x"})
        writer.finish()

    plain = io.BytesIO()
    write(plain)
    trailed = TrailedStream(open(tmp_path / "trailed.mcap", "wb"))
    write(trailed)
    # before close: Data End (opcode 0x0f, length 4, CRC 0), Footer (0x02, length 20, no summary), magic
    unfinished_end = b"\x0f" + struct.pack("<QI", 4, 0) + b"\x02" + struct.pack("<QQQI", 20, 0, 0, 0) + MAGIC
    assert (tmp_path / "trailed.mcap").read_bytes().endswith(unfinished_end)
    trailed.close()
    assert (tmp_path / "trailed.mcap").read_bytes() == plain.getvalue()


CRASHING_RECORDER = textwrap.dedent("""
    import sys, time
    from mcap_ros2._dynamic import serialize_dynamic
    from iapf_bringup.bags import mcap_layout as layout
    from iapf_bringup.bags.recorder import BagWriter
    TWIST = "geometry_msgs/msg/Twist"
    encode = serialize_dynamic(TWIST, layout.full_message_definition(TWIST))[TWIST]
    writer = BagWriter(sys.argv[1], max_bag_duration_s=0.1)
    for i in range(100000):
        writer.write("/cmd_vel", TWIST, encode({"linear": {"x": float(i)}}), 1_000_000_000 + i * 1_000_000)
        if (i + 1) % 25 == 0:
            writer.flush()
            print(i + 1, flush=True)
        time.sleep(0.0005)
""")
FLUSH_EVERY = 25
KILL_AFTER = 230


@pytest.fixture(scope="module")
def crashed_bag(tmp_path_factory):
    """A bag of a writer process SIGKILLed mid-run (1 ms of log time per message, files split every 0.1 s, the
    open chunk closed every 25 messages); yields (bag_dir, the message count of its complete chunks)."""
    bag_dir = tmp_path_factory.mktemp("crash") / "run"
    process = subprocess.Popen([sys.executable, "-c", CRASHING_RECORDER, str(bag_dir)], stdout=subprocess.PIPE,
                               text=True)
    flushed = 0
    while flushed < KILL_AFTER:
        line = process.stdout.readline()
        assert line, f"the writer ended early (status {process.poll()})"
        flushed = int(line)
    process.send_signal(signal.SIGKILL)
    assert process.wait(timeout=10) == -signal.SIGKILL
    printed = [int(line) for line in process.stdout.read().split()]
    process.stdout.close()
    yield bag_dir, max([flushed] + printed)


def test_a_killed_recording_is_read_by_standard_readers_to_its_last_complete_chunk(crashed_bag):
    bag_dir, flushed = crashed_bag
    assert not (bag_dir / "metadata.yaml").exists()
    files = bag_files(bag_dir)
    assert files == [bag_dir / f"run_{i}.mcap" for i in range(len(files))] and len(files) >= 3
    notes = []
    values = [float(i) for i in range(len(list(iter_bag(bag_dir, truncated=notes))))]
    # flushed: the last count printed after a flush; the kill may land between a flush and its print
    assert len(values) in (flushed, flushed + FLUSH_EVERY)
    assert len(notes) == 1 and notes[0].startswith(f"{files[-1].name}: not closed") and RECOVER_COMMAND in notes[0]
    standard = []
    for file in files:
        with open(file, "rb") as stream:
            standard += [message.log_time for _, _, message in make_reader(stream).iter_messages()]
        standard_ros2 = [m.ros_msg.linear.x for m in read_ros2_messages(str(file))]
        assert standard_ros2 == values[len(standard) - len(standard_ros2):len(standard)]
    assert standard == [1_000_000_000 + i * 1_000_000 for i in range(len(values))]
    with open(files[-1], "rb") as stream:
        assert make_reader(stream).get_summary() is None  # the file was really left unclosed
    with open(files[0], "rb") as stream:  # split files before the kill were closed
        assert make_reader(stream).get_summary().statistics.message_count == 100


def test_a_killed_recording_is_recovered_into_a_closed_bag(crashed_bag, tmp_path, capsys):
    from rerun.chunk import McapReader

    bag_dir, _ = crashed_bag
    source = list(iter_bag(bag_dir))
    assert recover_run([str(bag_dir), "-o", str(tmp_path / "recovered")]) == 0
    out = capsys.readouterr()
    assert f"wrote {len(source)} messages in {len(bag_files(bag_dir))} files" in out.out
    assert "not closed" in out.err and RECOVER_HINT not in out.err  # no advice to run what just ran
    recovered = bag_files(tmp_path / "recovered")  # now listed by metadata.yaml
    metadata = yaml.safe_load((tmp_path / "recovered" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["message_count"] == len(source) and len(metadata["files"]) == len(bag_files(bag_dir))
    assert [f["message_count"] for f in metadata["files"][:-1]] == [100] * (len(recovered) - 1)
    standard = []
    for file in recovered:
        with open(file, "rb") as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            standard += [message.data for _, _, message in reader.iter_messages()]
            (record,) = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        assert summary.statistics.message_count == len(list(read_ros2_messages(str(file))))
        assert summary.channels[1].metadata["offered_qos_profiles"] == ""
        assert McapReader(str(file)).info().message_count == summary.statistics.message_count
        assert yaml.safe_load(record.metadata["serialized_metadata"])["files"][-1]["path"] == file.name
    assert standard == [m.data for m in source]
    notes = []
    assert [m.log_time_ns for m in iter_bag(tmp_path / "recovered", truncated=notes)] == \
        [m.log_time_ns for m in source] and notes == []
    assert recover_run([str(bag_dir), "-o", str(tmp_path / "recovered")]) == 2  # an existing output: bad input
    assert "exists (a bag is never overwritten)" in capsys.readouterr().err


def test_a_killed_recording_converts_to_rrd_with_a_warning(crashed_bag, tmp_path, capsys):
    from iapf_bringup.bags.bag_to_rrd import run as convert_run

    bag_dir, _ = crashed_bag
    count = len(list(iter_bag(bag_dir)))
    assert convert_run([str(bag_dir), "-o", str(tmp_path / "crashed.rrd")]) == 0
    out = capsys.readouterr()
    assert f"logged {count} messages" in out.out
    assert "warning: run_" in out.err and "not closed" in out.err and RECOVER_COMMAND in out.err


@pytest.mark.ros
def test_a_killed_recording_plays_with_a_warning(crashed_bag, capsys):
    from iapf_bringup.bags.player import run as play_run

    bag_dir, _ = crashed_bag
    count = len(list(iter_bag(bag_dir)))
    assert play_run([str(bag_dir), "--rate", "10", "--order-gap", "0"]) == 0
    err = capsys.readouterr().err
    assert f"published {count} messages" in err
    assert "not closed" in err and RECOVER_COMMAND in err and "playing what is readable" in err


def test_recovery_of_unreadable_or_foreign_bags_is_a_clear_error_and_leaves_nothing(tmp_path, capsys):
    (tmp_path / "text.mcap").write_text("hello, not a bag")
    assert recover_run([str(tmp_path / "text.mcap")]) == 1
    assert capsys.readouterr().err.strip().startswith("bag_recover: error: ")
    assert not (tmp_path / "text_recovered").exists()
    with pytest.raises(BagReadError, match="no such bag"):
        recover_bag(tmp_path / "missing")


def test_unreadable_and_foreign_files_are_clear_errors(tmp_path):
    with pytest.raises(BagReadError, match="no such bag"):
        inspect_bag(tmp_path / "missing")
    (tmp_path / "text.mcap").write_text("hello, not a bag")
    with pytest.raises(BagReadError, match="not an MCAP file"):
        inspect_bag(tmp_path / "text.mcap")
    from mcap.writer import Writer

    with open(tmp_path / "foreign.mcap", "wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="test")
        schema = writer.register_schema("Foo", "jsonschema", b"{}")
        channel = writer.register_channel("/foo", "json", schema)
        writer.add_message(channel, 1, b"{}", 1)
        writer.finish()
    with pytest.raises(BagReadError, match="foreign MCAP file: profile ''"):
        inspect_bag(tmp_path / "foreign.mcap")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagReadError, match="holds no .mcap file"):
        inspect_bag(tmp_path / "empty")


def test_existing_bag_directory_and_unwritable_paths_are_refused(tmp_path):
    write_bag(tmp_path / "run", count=1)
    with pytest.raises(BagWriteError, match="already exists"):
        BagWriter(tmp_path / "run")
    (tmp_path / "file").write_text("x")
    with pytest.raises(BagWriteError, match="cannot create bag directory"):
        BagWriter(tmp_path / "file" / "bag")


def test_full_disk_raises_bag_write_error(tmp_path):
    writer = BagWriter(tmp_path / "full", chunk_size_bytes=1024, opener=lambda path: open(os.devnull.replace(
        "null", "full"), "wb"))
    with pytest.raises(BagWriteError) as caught:
        for i in range(200):
            writer.write("/scan", SCAN, scan_bytes(i), i)
    assert caught.value.__cause__.errno == errno.ENOSPC


def test_topic_selection_names_regex_and_exclusion():
    everything = TopicSelection(exclude_regex="/(rosout|parameter_events)")
    assert everything.selects("/scan") and not everything.selects("/rosout")
    chosen = TopicSelection(topics="/scan, /cmd_vel", topics_regex="/iapf/.*", exclude_regex="/iapf/markers")
    assert [t for t in ["/scan", "/cmd_vel", "/odom", "/iapf/status", "/iapf/markers"] if chosen.selects(t)] == \
        ["/scan", "/cmd_vel", "/iapf/status"]
