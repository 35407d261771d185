"""random_baseline draws from the blocks design_poses kept, with the same result as evaluating
the candidates' Jacobians again."""
import dataclasses

import numpy as np

from optcal.analysis.design import design_poses, random_baseline
from optcal.analysis.observability import scaled_blocks
from optcal.model import ParameterLayout


def test_kept_blocks_are_the_candidates_blocks_and_give_the_same_baseline(paper_robot):
    layout = ParameterLayout.for_robot(paper_robot)
    sel = design_poses(layout, 8, index="O1", candidates=200, seed=3)
    assert np.array_equal(sel.blocks, scaled_blocks(sel.layout, sel.candidates, sel.measure))
    kept = random_baseline(sel, 5, seed=4)
    again = random_baseline(dataclasses.replace(sel, blocks=None), 5, seed=4)
    assert [r.as_dict() for r in kept] == [r.as_dict() for r in again]
