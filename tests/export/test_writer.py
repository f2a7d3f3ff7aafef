"""The writer: all files or none, no overwrite without force, byte-identical exports."""

import os

import pytest
from conftest import mapped

from planner.errors import InputError
from planner.export import export_plan, write_outputs
from planner.export import writer as writer_module


def listing(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_writes_a_new_folder_with_every_file(tmp_path):
    out = tmp_path / "a" / "build"
    paths = write_outputs(out, {"x.ls": "text\n", "y.xml": b"<a/>"})
    assert paths == [out / "x.ls", out / "y.xml"]
    assert listing(out) == {"x.ls": b"text\n", "y.xml": b"<a/>"}
    assert sorted(p.name for p in out.parent.iterdir()) == ["build"]   # no temporary left


def test_never_overwrites_without_force_and_keeps_other_files(tmp_path):
    out = tmp_path / "build"
    out.mkdir()
    (out / "trajectory.csv").write_text("from the build stage\n")
    write_outputs(out, {"x.ls": "one\n"})
    with pytest.raises(InputError, match="force"):
        write_outputs(out, {"x.ls": "two\n", "new.txt": "n\n"})
    assert listing(out) == {"trajectory.csv": b"from the build stage\n", "x.ls": b"one\n"}
    write_outputs(out, {"x.ls": "two\n", "new.txt": "n\n"}, force=True)
    assert listing(out) == {"new.txt": b"n\n", "trajectory.csv": b"from the build stage\n",
                            "x.ls": b"two\n"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["build"]


def test_a_stop_midway_leaves_the_previous_outputs(tmp_path, monkeypatch):
    out = tmp_path / "build"
    write_outputs(out, {"a.ls": "old a\n", "b.mod": "old b\n"})
    before = listing(out)
    real = writer_module._write_file
    calls = []

    def dying(path, data):
        calls.append(path.name)
        if len(calls) == 2:
            raise KeyboardInterrupt("stopped while writing")
        real(path, data)
    monkeypatch.setattr(writer_module, "_write_file", dying)
    with pytest.raises(KeyboardInterrupt):
        write_outputs(out, {"a.ls": "new a\n", "b.mod": "new b\n"}, force=True)
    assert listing(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["build"]
    # a failure at the swap itself leaves the previous outputs too
    monkeypatch.setattr(writer_module, "_write_file", real)

    def no_swap(a, b):
        raise OSError("disk gone")
    monkeypatch.setattr(writer_module, "_swap", no_swap)
    with pytest.raises(OSError):
        write_outputs(out, {"a.ls": "new a\n", "b.mod": "new b\n"}, force=True)
    assert listing(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["build"]


def test_the_fallback_swap_by_two_renames_gives_the_new_set(tmp_path, monkeypatch):
    out = tmp_path / "build"
    write_outputs(out, {"a.ls": "old\n", "keep.csv": "k\n"})
    monkeypatch.setattr(writer_module, "_exchange", lambda a, b: False)
    write_outputs(out, {"a.ls": "new\n"}, force=True)
    assert listing(out) == {"a.ls": b"new\n", "keep.csv": b"k\n"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["build"]


@pytest.mark.parametrize("files,match", [({"../x": "a"}, "plain file name"),
                                         ({"a/b": "a"}, "plain file name"),
                                         ({".hidden": "a"}, "plain file name"),
                                         ({"x": 3}, "str or bytes")])
def test_bad_names_and_values_are_refused_before_writing(tmp_path, files, match):
    with pytest.raises(InputError, match=match):
        write_outputs(tmp_path / "out", files)
    assert not (tmp_path / "out").exists()


def test_a_file_in_place_of_the_folder_is_refused(tmp_path):
    (tmp_path / "out").write_text("x")
    with pytest.raises(InputError, match="not a folder"):
        write_outputs(tmp_path / "out", {"a": "b"})


def test_two_exports_are_byte_identical(arm, tmp_path, monkeypatch):
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    jt = mapped(arm)
    a = export_plan(jt, tmp_path / "a", name="HEY", timestamp=1.7e9)
    b = export_plan(jt, tmp_path / "b", name="HEY", timestamp=1.7e9)
    assert listing(tmp_path / "a") == listing(tmp_path / "b")
    program = "HEY.ls" if arm.startswith("fanuc") else "HEY.mod"
    assert sorted(a.files) == sorted([program, "trajectory.xml", "joints.csv", "limits.txt"])
    assert [p.name for p in a.written] == sorted(a.files) == [p.name for p in b.written]
    # the date is the given one, not the clock; SOURCE_DATE_EPOCH wins over it
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1000000000")
    c = export_plan(jt, None, name="HEY", timestamp=1.7e9)
    assert c.written == () and c.files[program] != a.files[program]
    d = export_plan(jt, None, name="HEY", timestamp=12345)
    assert c.files == d.files


def test_export_refuses_to_overwrite_without_force(tmp_path):
    jt = mapped("abb_irb120")
    export_plan(jt, tmp_path / "b", name="HEY")
    stamp = os.stat(tmp_path / "b" / "HEY.mod").st_mtime_ns
    with pytest.raises(InputError, match="force"):
        export_plan(jt, tmp_path / "b", name="HEY", zone="z10")
    assert os.stat(tmp_path / "b" / "HEY.mod").st_mtime_ns == stamp
    e = export_plan(jt, tmp_path / "b", name="HEY", zone="z10", force=True)
    assert "z10" in (tmp_path / "b" / "HEY.mod").read_text() and e.instructions.zones[1] == "z10"


def test_export_writes_every_page_of_a_split_program(tmp_path):
    jt = mapped("fanuc_lrmate200ic")
    e = export_plan(jt, tmp_path / "b", name="HEY", program_options={"moves_per_page": 50})
    pages = [f"HEY{k}.ls" for k in range(1, -(-len(e.instructions) // 50) + 1)]
    assert sorted(p.name for p in e.written) == sorted(
        ["HEY.ls", *pages, "trajectory.xml", "joints.csv", "limits.txt"])
    assert "no checked limit exceeded" in (tmp_path / "b" / "limits.txt").read_text()


@pytest.mark.parametrize("formats, match", [
    (["tp", "gif"], "unknown format"),
    (["rapid", "xml"], "not a program for the fanuc_lrmate200ic controller"),
], ids=["unknown", "other-controller"])
def test_export_refuses_formats_it_cannot_write_before_any_work(tmp_path, formats, match):
    jt = mapped("fanuc_lrmate200ic")
    with pytest.raises(InputError, match=match) as caught:
        export_plan(jt, tmp_path / "b", name="HEY", formats=formats,
                    keys={"formats": "outputs.formats"}, source="show.yaml:40")
    assert "outputs.formats" in str(caught.value) and "show.yaml:40" in str(caught.value)
    assert not (tmp_path / "b").exists()
