"""otg-solve, the JSON-lines front end of the OTG: defaults, unknown keys,
malformed lines, error codes, --sample, --repeat and bad options."""

from __future__ import annotations

import json
import math
import subprocess

import pytest

from conftest import binary

EINVAL, ERANGE, ENONFINITE, ELIMITS, EINFEASIBLE = -1, -2, -11, -12, -13

BASE = {"p0": [0.0], "pt": [2.0], "vmax": [1.0], "amax": [1.0], "jmax": [1.0]}


def run(lines, *args, check_rc=True):
    text = "".join((ln if isinstance(ln, str) else json.dumps(ln)) + "\n" for ln in lines)
    p = subprocess.run([str(binary("otg-solve")), *args], input=text.encode(), capture_output=True, timeout=120)
    if check_rc:
        assert p.returncode == 0, p.stderr.decode()
    return [json.loads(x) for x in p.stdout.decode().splitlines()]


def one(problem, *args):
    out = run([problem], *args)
    assert len(out) == 1
    return out[0]


def test_ok_output_and_defaults():
    r = one(BASE)
    assert r["result"] == "ok"
    # 0 -> 2 at rest with v, a, j limits 1: reaches vmax and amax exactly, T = 4
    assert abs(r["duration"] - 4.0) < 1e-9
    assert len(r["dof_durations"]) == 1 and abs(r["dof_durations"][0] - 4.0) < 1e-9
    assert r["sync_used"] == "time"
    assert r["flags"] == []
    explicit = one(dict(BASE, v0=[0.0], a0=[0.0], vt=[0.0], at=[0.0], sync="time", interface="position",
                        min_duration=0))
    assert explicit == r
    nulls = one(dict(BASE, v0=None, vt=None, sync=None, interface=None, min_duration=None))
    assert nulls == r


def test_numbers_printed_with_17_digits():
    problem = {"p0": [0.0], "pt": [0.1], "vmax": [0.3], "amax": [0.7], "jmax": [1.1]}
    text = subprocess.run([str(binary("otg-solve"))], input=json.dumps(problem) + "\n",
                          capture_output=True, text=True, timeout=30).stdout
    r = json.loads(text)
    # %.17g: the printed text is exactly the round-trip form of the double
    assert f'"duration":{r["duration"]:.17g},' in text


def test_unknown_keys_ignored():
    r = one(dict(BASE, comment="hello", nested={"a": [1, {"b": None}], "c": True}, extra=[1, "x"]))
    assert r["result"] == "ok" and abs(r["duration"] - 4.0) < 1e-9


def test_malformed_lines_then_good_lines_in_order():
    lines = [
        json.dumps(BASE),
        '{"p0": [0.0], "pt": [2.0],',                       # truncated
        "not json",
        "   ",                                               # blank: no answer
        json.dumps(dict(BASE, pt=[1.0])),
        '[1, 2, 3]',                                         # not an object
        '{"p0": [0.0], "pt": [2.0], "vmax": [1.0], "amax": [1.0], "jmax": [1.0]} trailing',
        json.dumps(dict(BASE, pt=[3.0])),
    ]
    out = run(lines)
    assert [o["result"] for o in out] == ["ok", "error", "error", "ok", "error", "error", "ok"]
    assert out[1]["code"] == EINVAL and out[1]["error"].startswith("line 2: invalid JSON at column")
    assert out[2]["error"].startswith("line 3: invalid JSON at column 1:")
    assert out[4]["error"] == "line 6: expected a JSON object, got array"
    col = lines[6].index("trailing") + 1
    assert out[5]["error"].startswith(f"line 7: invalid JSON at column {col}: unexpected text after the value")
    assert out[6]["duration"] > out[3]["duration"]


@pytest.mark.parametrize("problem,message", [
    (dict(BASE, pt=[1.0, 2.0]), 'key "pt": expected an array of 1 numbers, got 2'),
    ({"p0": [0.0] * 6, "pt": [1.0] * 6, "vmax": [1.0] * 5, "amax": [1.0] * 6, "jmax": [1.0] * 6},
     'key "vmax": expected an array of 6 numbers, got 5'),
    ({"p0": [0.0] * 9, "pt": [1.0] * 9, "vmax": [1.0] * 9, "amax": [1.0] * 9, "jmax": [1.0] * 9},
     'key "p0": expected an array of 1 to 8 numbers, got 9'),
    (dict(BASE, p0=[]), 'key "p0": expected an array of 1 to 8 numbers, got 0'),
    (dict(BASE, vmax=1.0), 'key "vmax": expected an array of numbers, got number'),
    (dict(BASE, amax=["1"]), 'key "amax": element 0 is a string, expected a number'),
    ({"p0": [0.0], "pt": [1.0], "vmax": [1.0], "amax": [1.0]}, 'key "jmax" is missing'),
    (dict(BASE, sync="fast"), 'key "sync": expected "time", "phase", "time_if_necessary" or "none"'),
    (dict(BASE, interface=1), 'key "interface": expected a string, got number'),
    (dict(BASE, min_duration=-1), 'key "min_duration": must be >= 0'),
    (dict(BASE, selected=[1]), 'key "selected": element 0 is a number, expected a boolean'),
    (dict(BASE, selected=[True, False]), 'key "selected": expected an array of 1 booleans, got 2'),
])
def test_input_errors(problem, message):
    r = one(problem)
    assert r == {"result": "error", "code": EINVAL, "error": "line 1: " + message}


def test_duplicate_key():
    r = run(['{"p0":[0],"p0":[1],"pt":[2],"vmax":[1],"amax":[1],"jmax":[1]}'])[0]
    assert r["code"] == EINVAL and r["error"] == 'line 1: key "p0": given twice'


@pytest.mark.parametrize("problem,code", [
    ('{"p0":[0,1e400],"pt":[1,1],"vmax":[1,1],"amax":[1,1],"jmax":[1,1]}', ENONFINITE),
    ('{"p0":[0,0],"pt":[1,1],"vmax":[1,0],"amax":[1,1],"jmax":[1,1]}', ELIMITS),
    ('{"p0":[0,0],"pt":[1,1],"vmax":[1,1],"amax":[1,1],"jmax":[1,-1]}', ELIMITS),
    ('{"p0":[0,0],"pt":[1,1],"vmax":[1,1],"vmin":[-1,0.5],"amax":[1,1],"jmax":[1,1]}', ELIMITS),
    ('{"p0":[0,0],"pt":[1,1],"vt":[0,2],"vmax":[1,1],"amax":[1,1],"jmax":[1,1]}', EINFEASIBLE),
    ('{"p0":[0,0],"pt":[1,1],"at":[0,2],"vmax":[1,1],"amax":[1,1],"jmax":[1,1]}', EINFEASIBLE),
])
def test_library_error_codes_name_the_dof(problem, code):
    r = run([problem])[0]
    assert r["result"] == "error" and r["code"] == code, r
    assert r["error"].startswith("line 1: dof 1: "), r


def test_sample_shape_and_limits():
    problem = {"p0": [0.0, 1.0, -2.0], "pt": [2.0, -1.0, 0.5], "v0": [0.3, 0.0, 0.0], "vt": [0.0, 0.2, 0.0],
               "vmax": [1.0, 2.0, 0.5], "amax": [1.0, 3.0, 0.5], "jmax": [1.0, 5.0, 2.0]}
    dt = 0.01
    r = one(problem, "--sample", str(dt))
    T = r["duration"]
    t = r["t"]
    assert t[0] == 0.0 and abs(t[-1] - T) < 1e-12
    assert len(t) == math.floor(T / dt) + 1 + (1 if (math.floor(T / dt)) * dt < T else 0)
    assert all(b > a for a, b in zip(t, t[1:]))
    for key in "pvaj":
        assert len(r[key]) == len(t)
        assert all(len(row) == 3 for row in r[key])
    for i in range(3):
        for k in range(len(t)):
            assert abs(r["v"][k][i]) <= problem["vmax"][i] * (1 + 1e-12)
            assert abs(r["a"][k][i]) <= problem["amax"][i] * (1 + 1e-12)
            assert abs(r["j"][k][i]) <= problem["jmax"][i] * (1 + 1e-12)
        assert r["p"][0][i] == problem["p0"][i]
        assert abs(r["p"][-1][i] - problem["pt"][i]) < 1e-8
        assert abs(r["v"][-1][i] - problem["vt"][i]) < 1e-8
        assert abs(r["a"][-1][i]) < 1e-10
        # samples are consistent with each other: p is the integral of v
        for k in range(len(t) - 1):
            h = t[k + 1] - t[k]
            mid = r["p"][k][i] + h * r["v"][k][i] + h * h / 2 * r["a"][k][i] + h ** 3 / 6 * r["j"][k][i]
            # (a jerk switch inside the step changes p by at most 2 jmax h^3 / 6)
            assert abs(mid - r["p"][k + 1][i]) <= problem["jmax"][i] * h ** 3 / 3 * 1.01 + 1e-12


def test_sample_too_many():
    r = one(dict(BASE, pt=[1e3]), "--sample", "1e-6")
    assert r["result"] == "error" and r["code"] == ERANGE and "more than" in r["error"]


def test_repeat_adds_calc_us():
    r = one(dict(BASE, p0=[0.0] * 6, pt=[1.0, 2, 3, 4, 5, 6], vmax=[1.0] * 6, amax=[1.0] * 6, jmax=[1.0] * 6),
            "--repeat", "25")
    assert r["result"] == "ok"
    assert isinstance(r["calc_us"], float) and 0.0 < r["calc_us"] < 1e5
    assert "calc_us" not in one(BASE)


@pytest.mark.parametrize("args", [
    ["--bogus"], ["--sample"], ["--sample", "0"], ["--sample", "-1"], ["--sample", "x"], ["--sample", "nan"],
    ["--repeat"], ["--repeat", "0"], ["--repeat", "-3"], ["--repeat", "1.5"], ["positional"],
])
def test_bad_options_exit_2(args):
    p = subprocess.run([str(binary("otg-solve")), *args], input=b"", capture_output=True, timeout=30)
    assert p.returncode == 2
    assert b"usage: otg-solve" in p.stderr
    assert p.stdout == b""


def test_help():
    p = subprocess.run([str(binary("otg-solve")), "--help"], capture_output=True, timeout=30)
    assert p.returncode == 0 and b"usage: otg-solve" in p.stdout


def test_long_lines():
    ok_long = json.dumps(dict(BASE, comment="x" * 1_000_000))
    assert len(ok_long) < (1 << 20)
    too_long = json.dumps(dict(BASE, comment="x" * (1 << 20)))
    out = run([too_long, ok_long, json.dumps(BASE), "[" * 100000])
    assert out[0]["result"] == "error" and "longer than the maximum of 1048576 bytes" in out[0]["error"]
    assert out[1]["result"] == "ok" and out[2]["result"] == "ok"
    assert out[3]["result"] == "error" and "nested too deeply" in out[3]["error"]


def test_binary_garbage_does_not_crash():
    data = bytes(b for b in range(256) if b != 10) * 50 + b"\n" + json.dumps(BASE).encode() + b"\n" + b'{"p0":"\xff\x00"}\n'
    p = subprocess.run([str(binary("otg-solve"))], input=data, capture_output=True, timeout=30)
    assert p.returncode == 0
    out = [json.loads(x) for x in p.stdout.decode("utf-8", "replace").splitlines()]
    assert [o["result"] for o in out] == ["error", "ok", "error"]


def test_velocity_interface_and_flags():
    r = one({"p0": [0.0], "pt": [0.0], "v0": [0.0], "vt": [0.5], "vmax": [1.0], "amax": [1.0], "jmax": [1.0],
             "interface": "velocity"})
    assert r["result"] == "ok" and r["duration"] > 0
    # the position is free: pt may be left out, any pt gives the same answer
    assert one({"p0": [0.0], "vt": [0.5], "vmax": [1.0], "amax": [1.0], "jmax": [1.0], "interface": "velocity"}) == r
    assert one({"p0": [0.0], "pt": [7.0], "vt": [0.5], "vmax": [1.0], "amax": [1.0], "jmax": [1.0],
                "interface": "velocity"}) == r
    assert one({"p0": [0.0], "vt": [0.5], "vmax": [1.0], "amax": [1.0], "jmax": [1.0]})["error"] == \
        'line 1: key "pt" is missing'
    beyond = one(dict(BASE, v0=[3.0]))
    assert beyond["result"] == "ok" and "braking" in beyond["flags"]
    nonlin = one({"p0": [0.0, 0.0], "pt": [1.0, 2.0], "v0": [0.2, 0.0], "vmax": [1.0, 1.0], "amax": [1.0, 1.0],
                  "jmax": [1.0, 1.0], "sync": "phase"})
    assert nonlin["sync_used"] == "time" and "phase_fallback" in nonlin["flags"]
    lin = one({"p0": [0.0, 0.0], "pt": [1.0, 2.0], "vmax": [1.0, 1.0], "amax": [1.0, 1.0], "jmax": [1.0, 1.0],
               "sync": "phase"})
    assert lin["sync_used"] == "phase" and lin["flags"] == []


def test_selection_and_min_duration():
    two = {"p0": [0.0, 0.0], "pt": [1.0, 3.0], "vmax": [1.0, 1.0], "amax": [1.0, 1.0], "jmax": [1.0, 1.0]}
    r = one(dict(two, selected=[True, False]))
    assert r["result"] == "ok"
    alone = one({"p0": [0.0], "pt": [1.0], "vmax": [1.0], "amax": [1.0], "jmax": [1.0]})
    assert abs(r["duration"] - alone["duration"]) < 1e-12
    slow = one(dict(two, min_duration=10.0))
    assert abs(slow["duration"] - 10.0) < 1e-9


@pytest.mark.parametrize("s", [1e-300, 1e-170, 1e-160, 1.0, 1e160, 1e250, 1e300, 1e308])
def test_every_scale(s):
    """0 -> s at rest with every limit s: 4 (1/2)^(1/3) s, ending at s at rest (issue 11)."""
    r = one({"p0": [0.0], "pt": [s], "vmax": [s], "amax": [s], "jmax": [s]}, "--sample", "0.5")
    assert r["result"] == "ok" and r["flags"] == []
    assert abs(r["duration"] - 4.0 * 0.5 ** (1.0 / 3.0)) < 1e-12
    assert abs(r["p"][-1][0] - s) <= 1e-12 * s and abs(r["v"][-1][0]) <= 1e-12 * s


def test_range_error_names_the_dof():
    r = one({"p0": [0.0, 0.0], "pt": [1.0, 1.0], "vmax": [1.0, 1e-30], "amax": [1.0, 1.0], "jmax": [1.0, 1.0]})
    assert r["result"] == "error" and r["code"] == ERANGE
    assert r["error"].startswith("line 1: dof 1: value out of range: its limits and state span more than 2^64")


def test_motion_beyond_the_duration_cap():
    r = one({"p0": [0.0], "pt": [1e15], "vmax": [1.0], "amax": [1.0], "jmax": [1.0]})
    assert r["result"] == "error" and r["code"] == EINFEASIBLE
    assert "the motion takes longer than 100000 s" in r["error"]
