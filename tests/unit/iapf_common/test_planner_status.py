"""The planner's typed status fields: published as key/values and read back; unknown values are refused."""
import pytest

from iapf_common.planner_status import FaultCode, GoalFailure, PlannerMode, PlannerStatusFields


@pytest.mark.parametrize("fields", [
    PlannerStatusFields(PlannerMode.GOAL),
    PlannerStatusFields(PlannerMode.HOLD, (FaultCode.NO_SCAN, FaultCode.POSE_STALE)),
    PlannerStatusFields(PlannerMode.FAILED, failure=GoalFailure.NO_PROGRESS)])
def test_fields_go_out_as_key_values_and_come_back(fields):
    values = fields.key_values()
    assert all(isinstance(value, str) for value in values.values())
    assert PlannerStatusFields.from_key_values({**values, "status": "words"}) == fields


def test_the_key_values_read_as_people_would_type_them():
    fields = PlannerStatusFields(PlannerMode.HOLD, (FaultCode.SCAN_REJECTED, FaultCode.CLOCK_JUMPED_BACK))
    assert fields.key_values() == {"mode": "hold", "fault_codes": "scan_rejected clock_jumped_back", "failure": ""}


@pytest.mark.parametrize("values, problem", [
    ({"mode": "goal", "fault_codes": ""}, "failure"),
    ({"mode": "flying", "fault_codes": "", "failure": ""}, "flying"),
    ({"mode": "hold", "fault_codes": "no_scan bad_luck", "failure": ""}, "bad_luck"),
    ({"mode": "failed", "fault_codes": "", "failure": "tired"}, "tired")])
def test_a_missing_field_or_an_unknown_value_is_refused(values, problem):
    with pytest.raises(ValueError, match=problem):
        PlannerStatusFields.from_key_values(values)
