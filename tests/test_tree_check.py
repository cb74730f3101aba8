"""``sag tree --check``: a tree file must load in our loader and in BehaviorTree.CPP 4 alike."""

from __future__ import annotations

from pathlib import Path

import pytest

from sag_app.cli import main
from sag_app.mission.leaf_registry import build_registry
from sag_app.tree import btcpp, check, loader
from sag_app.tree.xml_parser import XmlElement, parse_xml_file, parse_xml_string

REPO = Path(__file__).resolve().parents[1]
SAG_TREE = REPO / "trees" / "sag.xml"
needs_btcpp = pytest.mark.skipif(
    btcpp.import_btcpp() is None,
    reason="behaviortreepy (BehaviorTree.CPP 4 bindings) is not installed or does not load "
    "(wheels: Linux x86_64 only)",
)

ACTION_UNDER_REACTIVE_SEQUENCE = """<root BTCPP_format="4" main_tree_to_execute="M">
  <BehaviorTree ID="M">
    <ReactiveSequence>
      <ObjectDetected target="{object}"/>
      <Action ID="ArmPosture" posture="home"/>
    </ReactiveSequence>
  </BehaviorTree>
</root>
"""


def _write(tmp_path: Path, text: str, name: str = "t.xml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _elements(element: XmlElement) -> list[tuple[str, int]]:
    found = [(element.tag, element.line)]
    for child in element.children:
        found.extend(_elements(child))
    return found


def test_btcpp_document_keeps_every_line_and_drops_only_leaf_ports() -> None:
    registry = build_registry()
    root = parse_xml_file(SAG_TREE)
    rewritten = parse_xml_string(btcpp.btcpp_document(root, registry))
    assert _elements(rewritten) == _elements(root)
    text = btcpp.btcpp_document(root, registry)
    assert 'posture="carry"' not in text and 'name="carry_posture"' in text
    assert 'num_attempts="8"' in text and 'target="{object}"' in text  # built-in, SubTree


@pytest.mark.parametrize("use_btcpp", [True, False])
def test_the_mission_tree_passes(use_btcpp: bool, capsys: pytest.CaptureFixture[str]) -> None:
    result = check.check_tree_file(SAG_TREE, build_registry(), use_btcpp=use_btcpp)
    assert result.ok, result.report()
    assert result.btcpp_checked == (use_btcpp and btcpp.import_btcpp() is not None)


def test_cli_checks_the_default_tree(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(REPO)
    assert main(["tree", "--check"]) == 0
    assert "trees/sag.xml: ok in sag" in capsys.readouterr().out


def test_action_under_reactive_sequence_is_flagged_with_file_and_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = _write(tmp_path, ACTION_UNDER_REACTIVE_SEQUENCE)
    assert main(["tree", "--check", str(SAG_TREE), str(bad)]) == 2
    captured = capsys.readouterr()
    assert f"{SAG_TREE}: ok" in captured.out
    assert f'{bad}:5: <Action ID="ArmPosture"> directly under a ReactiveSequence' in captured.err


@needs_btcpp
def test_btcpp_rejects_what_sag_would_have_accepted(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Before our loader mirrored the rule, only BT.CPP refused the file; the check says so."""
    monkeypatch.setattr(loader, "_check_reactive_sequences", lambda _element: None)
    bad = _write(tmp_path, ACTION_UNDER_REACTIVE_SEQUENCE)
    result = check.check_tree_file(bad, build_registry())
    assert result.ours is None and result.btcpp is not None and not result.ok
    assert result.report().startswith(f"{bad}:5: sag accepts it, BehaviorTree.CPP 4 rejects it")
    assert "Unknown node type: Action" in result.report()


@needs_btcpp
@pytest.mark.parametrize(
    "node",
    [
        '<RetryUntilSuccessful num_attempts="0"><AlwaysSuccess/></RetryUntilSuccessful>',
        '<Timeout msec="0"><AlwaysSuccess/></Timeout>',
    ],
)
def test_our_stricter_checks_are_reported_as_such(tmp_path: Path, node: str) -> None:
    """Deliberate: BT.CPP takes these (never-run child, timer off), our loader refuses them."""
    text = f'<root BTCPP_format="4">\n<BehaviorTree ID="M">\n{node}\n</BehaviorTree>\n</root>\n'
    result = check.check_tree_file(_write(tmp_path, text), build_registry())
    assert result.btcpp is None and result.ours is not None and result.ours.line == 3
    assert result.report().endswith("(sag rejects it; BehaviorTree.CPP accepts it)")


@needs_btcpp
def test_a_file_both_reject_reports_both(tmp_path: Path) -> None:
    text = '<root BTCPP_format="4">\n<BehaviorTree ID="M">\n<Sequence/>\n</BehaviorTree>\n</root>\n'
    result = check.check_tree_file(_write(tmp_path, text), build_registry())
    assert result.ours is not None and result.btcpp is not None
    assert "BehaviorTree.CPP rejects it too" in result.report()


def test_without_the_bindings_only_our_loader_checks(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    monkeypatch.setattr(check, "import_btcpp", lambda: None)
    bad = _write(tmp_path, ACTION_UNDER_REACTIVE_SEQUENCE)
    assert check.check_command([SAG_TREE], build_registry()) == 0
    assert "behaviortreepy is not installed" in caplog.text
    result = check.check_tree_file(bad, build_registry())
    assert not result.btcpp_checked and result.report().endswith("not checked in BT.CPP)")


def test_malformed_xml_is_rejected_with_its_line(tmp_path: Path) -> None:
    bad = _write(tmp_path, '<root BTCPP_format="4">\n<BehaviorTree ID="M">\n</root>\n')
    result = check.check_tree_file(bad, build_registry())
    assert not result.ok and result.ours is not None and result.ours.line == 3


@needs_btcpp
def test_a_leaf_named_like_a_btcpp_builtin_is_reported(tmp_path: Path) -> None:
    registry = build_registry()
    registry.register("Script", lambda name: None)
    result = check.check_tree_file(SAG_TREE, registry)
    assert result.ours is None and "ID [Script] already registered" in (result.btcpp or "")
