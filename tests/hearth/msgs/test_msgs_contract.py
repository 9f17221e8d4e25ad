"""The committed generated code matches the .proto files, and the contract's conventions hold."""

import shutil
import subprocess
import sys

import pytest

import hearth.msgs as msgs
from hearth.msgs import generate

# Messages that travel on the bus on their own; each must carry a Header as field 1.
ENVELOPES = ["Clock", "SceneGraph", "RawActivityLabel", "ActivityObservation", "Prediction",
             "PredictionRequest", "Question", "Answer", "RobotTask", "TaskStatus", "RobotState",
             "LidarScan", "CameraFrame", "ServiceHealth"]


def test_committed_code_matches_protos():
    assert generate.check() == []


def test_check_detects_a_hand_edit(tmp_path):
    edited = tmp_path / "v1"
    shutil.copytree(generate.OUT_DIR, edited)
    path = edited / "robot_pb2.py"
    path.write_text(path.read_text() + "\n# hand edit\n")
    (edited / "stale_pb2.py").write_text("")
    problems = generate.check(edited)
    assert any(p.startswith("differs: hearth/msgs/v1/robot_pb2.py") for p in problems)
    assert any("stale" in p and "stale_pb2.py" in p for p in problems)


def test_check_command_exit_status():
    r = subprocess.run([sys.executable, "-m", "hearth.msgs.generate", "--check"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("name", ENVELOPES)
def test_envelopes_start_with_header(name):
    desc = msgs.message_type(f"hearth.v1.{name}").DESCRIPTOR
    field = desc.fields_by_number[1]
    assert field.name == "header" and field.message_type.full_name == "hearth.v1.Header"


def test_generated_modules_keep_schema_file_names():
    # MCAP schemas and the descriptor pool use the .proto path, not the Python module path.
    assert msgs.Prediction.DESCRIPTOR.file.name == "hearth/v1/prediction.proto"
    assert msgs.CameraFrame.DESCRIPTOR.file.dependencies[0].name == "hearth/v1/header.proto"


def test_round_trip_and_lookup():
    p = msgs.Prediction(model_id="m", tick=3)
    w = p.windows.add(window=3)
    w.relocations.add(object="mug", destination="table", prob=0.8)
    p.header.CopyFrom(msgs.Header(stamp_ns=1, seq=2, source="predictor", home_id="h"))
    again = msgs.message_type(msgs.full_name(p)).FromString(p.SerializeToString())
    assert again == p and again.windows[0].relocations[0].destination == "table"
    with pytest.raises(KeyError, match="known"):
        msgs.message_type("hearth.v1.Nope")
