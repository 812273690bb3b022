"""Persistence: SQLite (WAL, durable learns), JSON export / import, settings guard."""

from __future__ import annotations

import json
import sqlite3
from dataclasses import replace

import numpy as np
import pytest

from services.library.config import FeatureConfig, LibraryConfig
from services.library.library import Library
from services.library.store import TemplateStore, templates_from_json
from services.library.templates import Template


def test_learns_are_on_disk_when_learn_returns(tmp_path, letters5):
    db = tmp_path / "lib.sqlite"
    lib = Library(LibraryConfig(db_path=str(db)))
    for s in letters5[:10]:
        lib.learn(s.points, s.label)
    # A second connection, while the first is still open, sees every learn.
    with sqlite3.connect(db) as other:
        assert other.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        total = other.execute("SELECT SUM(samples) FROM templates").fetchone()[0]
    assert total == 10
    lib.close()


def test_reopened_library_answers_like_the_one_that_learnt(tmp_path, letters5):
    cfg = LibraryConfig(db_path=str(tmp_path / "lib.sqlite"))
    lib = Library(cfg)
    for s in letters5[::2]:
        lib.learn(s.points, s.label)
    queries = letters5[1::2][:10]
    before = [lib.classify(s.points) for s in queries]
    lib.close()
    again = Library(cfg)
    assert len(again) == len(lib)
    for s, want in zip(queries, before, strict=True):
        assert again.classify(s.points) == want
    again.learn(letters5[1].points, letters5[1].label)
    assert Library(cfg).templates(letters5[1].label).templates[0].samples >= 2


def test_json_export_import_round_trip(letters5):
    lib = Library()
    for s in letters5[:20]:
        lib.learn(s.points, s.label)
    text = lib.export_json()
    copy = Library()
    assert copy.import_json(text) == len(lib)
    q = letters5[30].points
    assert copy.classify(q) == lib.classify(q)
    assert copy.import_json(text, replace=True) == len(lib) and len(copy) == len(lib)
    doc = json.loads(text)
    assert doc["format"].startswith("imitate-library-templates")


def test_json_from_other_settings_or_garbage_is_refused(letters5):
    lib = Library()
    lib.learn(letters5[0].points, "a")
    other = Library(LibraryConfig(features=FeatureConfig(resample_points=40)))
    with pytest.raises(ValueError, match="settings"):
        other.import_json(lib.export_json())
    with pytest.raises(ValueError, match="not an imitate-library-templates"):
        lib.import_json('{"templates": []}')
    doc = json.loads(lib.export_json())
    doc["templates"][0]["angle_m2"] = []
    with pytest.raises(ValueError, match="inconsistent"):
        templates_from_json(json.dumps(doc), settings=doc["settings"])


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda t: t.replace('"samples": 1', '"samples": 1e999', 1), "samples"),
        (lambda t: t.replace('"samples": 1', '"samples": 0', 1), "samples"),
        (lambda t: t[:-1] + ', "x": NaN}', "malformed"),
        (lambda t: t.replace('"label": "a"', '"label": "a/b"', 1), "label"),
        (
            lambda t: t[:-1] + ', "settings": {"a": ' + "[" * 100_000 + "]" * 100_000 + "}}",
            "deeply",
        ),
    ],
)
def test_an_export_is_read_as_strictly_as_a_request(letters5, change, needle):
    # The text comes from a client (library/import): a non-finite or NaN statistic, a label no
    # key can name, nesting that exhausts the stack must be refused, never stored.
    lib = Library()
    lib.learn(letters5[0].points, "a")
    text = lib.export_json()
    with pytest.raises(ValueError, match=needle):
        templates_from_json(change(text), settings=json.loads(text)["settings"])


def test_a_database_made_with_other_settings_is_refused(tmp_path, letters5):
    cfg = LibraryConfig(db_path=str(tmp_path / "lib.sqlite"))
    lib = Library(cfg)
    lib.learn(letters5[0].points, "a")
    lib.close()
    with pytest.raises(ValueError, match="feature settings"):
        Library(replace(cfg, features=FeatureConfig(resample_points=40)))


def test_thousands_of_templates_load_back_intact(tmp_path):
    rng = np.random.default_rng(0)
    settings = {"k": 1}
    store = TemplateStore(tmp_path / "big.sqlite", settings=settings)
    made = []
    for k in range(3000):
        feats = np.column_stack([rng.normal(size=(32, 2)), rng.uniform(-np.pi, np.pi, 32)])
        tpl = Template.create(feats, f"label{k % 40}")
        tpl.position_m2 += rng.random(32)
        made.append(tpl)
    store.save_many(made)
    store.close()
    loaded = TemplateStore(tmp_path / "big.sqlite", settings=settings).load()
    assert len(loaded) == 3000
    for a, b in zip(made, loaded, strict=True):
        assert a.template_id == b.template_id and a.label == b.label
        assert np.array_equal(a.position_mean, b.position_mean)
        assert np.array_equal(a.position_m2, b.position_m2)
        assert np.array_equal(a.angle_sum, b.angle_sum)


@pytest.mark.parametrize(
    ("calibration", "needle"),
    [
        ({"phantom": [0.1] * 200}, "no template here"),
        ({"a": [-1e9]}, "negative"),
        ({"a": [0.1] * 50}, "more than its"),
    ],
)
def test_an_import_cannot_bring_calibration_scores_its_templates_do_not_have(
    letters5, calibration, needle
):
    lib = Library()
    for s in letters5[:20]:
        lib.learn(s.points, s.label)
    labels = sorted({s.label for s in letters5[:20]})
    before = [lib.novelty_threshold(label) for label in labels]
    held = len(lib)
    source = Library()
    source.learn(letters5[0].points, "a")
    doc = json.loads(source.export_json())
    doc["calibration"] = calibration
    with pytest.raises(ValueError, match=needle):
        lib.import_json(json.dumps(doc))
    assert [lib.novelty_threshold(label) for label in labels] == before
    assert len(lib) == held
