"""rewardc.check gives what `rewardc check` gives: the same JSON objects and
the same text, on every golden file and on the paper's corpus."""

import pathlib
import sys

import pytest

import rewardc
from conftest import cli_json, corpus_rows, golden_files, run_cli, shared_dir


def summary(diags):
    errors = sum(d.severity == "error" for d in diags)
    warnings = sum(d.severity == "warning" for d in diags)
    parts = []
    if errors:
        parts.append(f"{errors} error{'' if errors == 1 else 's'}")
    if warnings:
        parts.append(f"{warnings} warning{'' if warnings == 1 else 's'}")
    return ", ".join(parts)


def assert_same_as_cli(path, task):
    path = str(path)
    want = cli_json("check", path, "--task", task, "--format", "json")
    got = rewardc.check(pathlib.Path(path), task)
    assert [d.to_dict() for d in got] == want["diagnostics"]
    assert all(d.file == want["file"] for d in got)
    # the text: each diagnostic as the CLI prints it, then the summary line
    text = run_cli("check", path, "--task", task, "--color", "never").stdout.decode()
    expected = "".join(str(d) + "\n" for d in got)
    if summary(got):
        expected += f"{summary(got)} in {path}\n"
    assert text == expected
    # only errors, as --no-warnings
    want_errors = cli_json("check", path, "--task", task, "--format", "json", "--no-warnings")
    assert [d.to_dict() for d in rewardc.check(pathlib.Path(path), task, warnings=False)] == want_errors["diagnostics"]
    return got


@pytest.mark.parametrize("path,task", golden_files(), ids=lambda x: getattr(x, "name", x))
def test_golden_files_match_the_cli(path, task):
    got = assert_same_as_cli(path, task)
    data = path.read_bytes()
    # bytes, and str where the file is valid UTF-8, give the same diagnostics
    assert rewardc.check(data, task, filename=str(path)) == got
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return
    if "\0" not in text:
        assert rewardc.check(text, rewardc.Task(task), filename=str(path)) == got


def test_golden_files_are_there():
    assert len(golden_files()) > 50


CORPUS = corpus_rows()


@pytest.mark.skipif(not CORPUS, reason="../shared/corpus is not present")
@pytest.mark.parametrize("path,task", CORPUS, ids=lambda x: getattr(x, "name", x))
def test_paper_corpus_matches_the_cli(path, task):
    assert_same_as_cli(path, task)


def test_corpus_is_found_when_shared_is_present():
    if shared_dir() is None:
        pytest.skip("../shared is not present")
    assert len(CORPUS) == 42


def test_diagnostic_fields():
    src = "def reward_function(copter_pos, target_pos):\n    d = copter_pos - target_pso\n    return -d[0] + target_pos[2]\n"
    (d,) = rewardc.check(src, "quadcopter/hovering")
    assert (d.severity, d.code, d.line, d.column, d.end, d.is_error) == ("error", "E0101", 2, 22, (2, 32), True)
    assert d.message == "unknown name `target_pso`"
    assert "help: did you mean `target_pos`?" in d.notes
    assert str(d).startswith("<string>:2:22: error[E0101]: unknown name `target_pso`\n")
    assert repr(d) == "<Diagnostic error[E0101] at 2:22: unknown name `target_pso`>"
    assert d.file == "<string>"
    assert rewardc.check(src, "quadcopter/hovering", filename="r.py")[0].file == "r.py"
    import pickle

    assert pickle.loads(pickle.dumps(d)) == d


def test_labels():
    src = "def reward_function(copter_pos, target_pos):\n    return np.linalg.norm(copter_pos - target_pos]\n"
    (d,) = rewardc.check(src, "quadcopter/hovering")
    assert d.code == "E0007"
    ((label),) = d.labels
    assert (label.message, label.line, label.column) == ("the bracket opened here", 2, 26)


def test_answer_in_markdown():
    answer = "Here is the reward:\n\n```python\ndef reward_function(copter_pos):\n    return -copter_pos[2] + bogus\n```\n"
    (d,) = rewardc.check(answer, "quadcopter/hovering")
    assert (d.code, d.line, d.column) == ("E0101", 5, 29)


def test_clean_reward_has_no_diagnostics(hovering):
    assert rewardc.check(open(hovering.manual_reward).read(), hovering) == []


def test_bad_task_and_source():
    with pytest.raises(rewardc.TaskError) as e:
        rewardc.check("def reward_function(x):\n    return x\n", "quadcopter/no_such_task")
    assert "quadcopter/no_such_task" in str(e.value) and e.value.errors
    assert isinstance(e.value, ValueError)
    with pytest.raises(TypeError, match="source must be str, bytes or a path"):
        rewardc.check(42, "quadcopter/hovering")
    with pytest.raises(TypeError, match="task must be"):
        rewardc.check("x", 3)
    with pytest.raises(FileNotFoundError):
        rewardc.check(pathlib.Path("/nonexistent/reward.py"), "quadcopter/hovering")


def test_explain():
    assert rewardc.explain("E0101").startswith("E0101 (error): ")
    with pytest.raises(ValueError, match="unknown diagnostic code `X1`"):
        rewardc.explain("X1")


def test_tasks_and_task():
    ids = rewardc.tasks()
    assert "quadcopter/hovering" in ids and len(ids) == 9 and ids == sorted(ids)
    want = cli_json("tasks", "--format", "json")
    for entry in want:
        t = rewardc.Task(entry["id"])
        assert (t.id, t.title, t.robot, t.path, t.goals) == (entry["id"], entry["title"], entry["robot"], entry["path"], entry["goals"])
        got = [{"name": o.name, "type": o.type, "dim": o.dim, "unit": o.unit, "meaning": o.meaning, "invariant": o.invariant}
               for o in t.observables]
        assert got == entry["observables"]
        assert t.success and all(g.formula for g in t.success)
        assert t.manual_reward and pathlib.Path(t.manual_reward).exists()
    t = rewardc.Task("quadcopter/hovering")
    assert t.observable("copter_pos").shape == (3,)
    assert t.observable("copter_rot").kind == "quaternion"
    with pytest.raises(KeyError):
        t.observable("nope")
    assert all(rewardc.Task(i).simulated for i in ids)  # every robot has its simulator
    assert rewardc.Task(pathlib.Path(t.path)) == t
    import pickle

    assert pickle.loads(pickle.dumps(t)) == t


def test_task_file_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("id = 3\n")
    with pytest.raises(rewardc.TaskError) as e:
        rewardc.Task(str(bad))
    assert all(str(bad) in line for line in e.value.errors)


def test_cli_version_says_the_module_was_built():
    text = run_cli("--version").stdout.decode()
    assert f"Python module: built for Python {sys.version_info.major}.{sys.version_info.minor} with pybind11" in text
    assert rewardc.__version__ in text.splitlines()[0]
