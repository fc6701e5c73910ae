"""formats_for / export / MIME, and the command line's exit statuses."""
import json
import subprocess
import sys

import pytest

from lib.exchange import MIME, export, formats_for
from lib.exchange.__main__ import main
from lib.model import Assembly, Program

from .conftest import ROOT, box_building, load_building, read_dxf, read_ifc

HOUSE = ROOT / "examples" / "buildings" / "02_house_two_storey.json"
PROGRAM = ROOT / "examples" / "programs" / "02_two_bedroom_flat.json"


def test_mime_types():
    assert MIME == {"dxf": "image/vnd.dxf", "ifc": "application/x-step", "csv": "text/csv"}


def test_filename_for(cast_flat):
    from lib.exchange import filename_for
    assert filename_for(load_building(HOUSE), "ifc") == "two-storey-house.ifc"
    assert filename_for(box_building(), "dxf") == "box.dxf"
    assert filename_for(cast_flat.layout, "csv").endswith(".csv") and filename_for(cast_flat.layout, "csv") != ".csv"


def test_formats_for_each_document(cast_flat):
    assert formats_for(box_building()) == ("dxf", "ifc")
    assert formats_for(cast_flat.layout) == ("dxf", "ifc", "csv")
    assert formats_for(cast_flat.casting) == ("dxf", "ifc", "csv")
    assert formats_for(cast_flat) == ("dxf", "ifc", "csv")
    assembly = Assembly.from_json(sorted((ROOT / "examples" / "assemblies").glob("*.json"))[0].read_text())
    assert formats_for(assembly) == ("dxf",)
    assert formats_for(Program.from_json(PROGRAM.read_text())) == ()
    assert formats_for(object()) == ()


def test_export_refuses_with_the_formats_it_can_take():
    with pytest.raises(ValueError, match=r"^a building can be exported as DXF or IFC, not as CSV$"):
        export(box_building(), "csv")
    with pytest.raises(ValueError, match="nothing to export"):
        export(Program.from_json(PROGRAM.read_text()), "dxf")
    with pytest.raises(ValueError, match="not as PDF"):
        export(box_building(), "pdf")


def test_export_does_not_change_the_document():
    b = load_building(HOUSE)
    before = b.to_json()
    export(b, "dxf")
    export(b, "ifc")
    assert b.to_json() == before


def project_dict(cast_flat):
    return {"schema": 1, "type": "project", "building": json.loads(HOUSE.read_text()),
            "program": cast_flat.layout.program.to_dict(), "layout": cast_flat.layout.to_dict(),
            "assembly": None, "irregular": None}


def test_project_exports_its_parts(cast_flat, tmp_path):
    from lib.model import Project
    project = Project.from_dict(project_dict(cast_flat))
    assert formats_for(project) == ("dxf", "ifc", "csv")
    doc = read_dxf(export(project, "dxf"))                       # the building's plan
    assert [i.dxf.name for i in doc.modelspace() if i.dxftype() == "INSERT"] == ["L0", "L1"]
    assert len(read_ifc(export(project, "ifc")).by_type("IfcBuildingStorey")) == 2
    assert export(project, "csv").startswith(b"record,")          # the layout's schedule
    layout_dxf = read_dxf(export(project, "dxf", part="layout"))
    assert "PANELS" in {layer.dxf.name for layer in layout_dxf.layers}
    with pytest.raises(ValueError, match="no 'assembly' part"):
        export(project, "dxf", part="assembly")


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "lib.exchange", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)


def test_cli_writes_each_format(tmp_path, cast_flat):
    out = tmp_path / "house.dxf"
    r = run_cli("dxf", HOUSE, "-o", out)
    assert r.returncode == 0, r.stderr
    assert read_dxf(out.read_bytes()).header["$INSUNITS"] == 6
    assert main(["ifc", str(HOUSE), "-o", str(tmp_path / "house.ifc")]) == 0
    assert read_ifc((tmp_path / "house.ifc").read_bytes()).by_type("IfcBuildingStorey")
    project = tmp_path / "project.json"
    project.write_text(json.dumps(project_dict(cast_flat)))
    assert main(["csv", str(project), "-o", str(tmp_path / "panels.csv")]) == 0
    assert (tmp_path / "panels.csv").read_text().startswith("record,storey,layer")


def test_cli_refuses_a_format_the_document_cannot_take(tmp_path):
    r = run_cli("csv", HOUSE, "-o", tmp_path / "x.csv")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "can be exported as DXF or IFC, not as CSV" in lines[0]
    assert not (tmp_path / "x.csv").exists()
    r = run_cli("ifc", PROGRAM, "-o", tmp_path / "x.ifc")
    assert r.returncode == 2 and "nothing to export as DXF, IFC or CSV" in r.stderr


def test_cli_bad_input_is_a_plain_sentence(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": 1, "levels": [')
    assert main(["dxf", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "not valid JSON" in err and "Traceback" not in err
    assert main(["dxf", str(tmp_path / "missing.json")]) == 2
    assert "cannot read" in capsys.readouterr().err
    wrong = tmp_path / "wrong.json"
    wrong.write_text('{"schema": 1, "type": "building", "levels": [{"id": "L0", "height_m": -3, "boundary": [0, 0, 4, 4]}]}')
    assert main(["ifc", str(wrong)]) == 2
    assert "levels[0].height_m" in capsys.readouterr().err
    assert main(["dxf", str(tmp_path / "x.json"), "--bogus"]) == 2
    typed = tmp_path / "typed.json"
    typed.write_text('{"type": ["building"]}')
    assert main(["dxf", str(typed)]) == 2
    assert "expected the document type as a string" in capsys.readouterr().err


def test_doctests():
    import doctest

    import lib.exchange
    import lib.exchange.geometry
    for mod in (lib.exchange, lib.exchange.geometry):
        res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
        assert res.failed == 0 and res.attempted > 0, mod.__name__
