"""Doors on the result: every required connection is drawn as a door where the sketch draws it
(issue 20 #8), checked against generated sketches whose doors are known."""
import math

import numpy as np
import pytest

from lib.model import IrregularDocument, Program
from lib.solvers.irregular import segment_image, synthesize_raster
from lib.solvers.irregular.sketches import sketch_image
from lib.views import irregular as V


@pytest.mark.parametrize("seed", [0, 1])
def test_each_required_connection_is_a_door_at_the_sketched_gap(seed):
    sk = sketch_image(seed)
    prog = Program.from_dict(sk.program_dict())
    seg = segment_image(np.array(sk.rgb), regions=12, program=prog)
    res = synthesize_raster(seg, prog, seed=0)
    assert res.status == "ok"
    doc = IrregularDocument(prog, None)
    marks = V.door_marks(doc, V.IrregularView(mode="raster"), res, seg)
    assert sorted(tuple(sorted((m.a, m.b))) for m in marks) == sorted(tuple(sorted(p)) for p in prog.adjacency)
    for m in marks:
        centre = tuple(0.5 * (a + b) for a, b in zip(*m.ends_m))
        # the sketch's door between these two rooms (the generator knows where it drew it)
        true = [d for d in sk.doors if sorted(d.rooms) == sorted((m.a, m.b))]
        assert true and m.drawn
        assert min(math.dist(centre, d.centre_m) for d in true) < 0.3
