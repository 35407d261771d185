"""The prior on a campaign's robot errors (optcal.measures.prior), the F test of a candidate model
(optcal.study.campaign_select) and their study fields."""
from pathlib import Path

import numpy as np
import pytest
import scipy.stats
import yaml
from types import SimpleNamespace as NS

from optcal.errors import ProblemError
from optcal.measures.campaign import load_campaign
from optcal.measures.fit import fit_campaign
from optcal.measures.prior import PriorCampaignProblem, campaign_problem, mukca_tolerance, prior_scaling
from optcal.measures.problem import CampaignProblem
from optcal.measures.simulate import simulate_campaign
from optcal.model.layout import ParameterLayout
from optcal.study.campaign_file import parse_campaign_study
from optcal.study.campaign_select import choose_model, nested_f_test

RECIPES = [{"type": "pivot", "point": "s0", "rows": 12}, {"type": "pivot", "point": "s1", "rows": 12},
           {"type": "distance", "between": ["s0", "s1"]}]


@pytest.fixture(scope="module")
def campaign(paper_robot, tmp_path_factory):
    layout = ParameterLayout.for_robot(paper_robot, base=False, tool=False)
    dp = np.random.default_rng(3).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.5)
    path, _ = simulate_campaign(layout, dp, RECIPES, tmp_path_factory.mktemp("prior"), seed=4)
    return layout, path


def test_prior_rows_are_the_map_fit(campaign, paper_robot):
    layout, path = campaign
    plain = fit_campaign(CampaignProblem(layout, load_campaign(path, paper_robot)))
    loose = fit_campaign(PriorCampaignProblem(layout, load_campaign(path, paper_robot), {"length": 1e9, "angle": 1e9}))
    tight_problem = PriorCampaignProblem(layout, load_campaign(path, paper_robot), {"length": 1e-6, "angle": 1e-9})
    tight = fit_campaign(tight_problem)
    n = layout.n
    assert plain.converged and loose.converged and tight.converged
    # a prior far looser than the data changes nothing; a very tight one holds the robot at nominal
    assert np.allclose(loose.z[:n], plain.z[:n], atol=1e-6 * np.abs(plain.z[:n]).max())
    assert np.abs(tight.z[:n]).max() < 1e-2 * np.abs(plain.z[:n]).max()
    # the solver's cost is the data's plus the prior rows' (MAP), and the rows are 1/tol
    S = tight_problem.regularization_scaling
    r = tight_problem.residual(tight.x)
    assert r.shape == (tight_problem.n_data + tight_problem.n_x,) == (tight_problem.n_rows,)
    assert np.allclose(r[tight_problem.n_data:], S * tight.x)
    assert tight_problem.cost(tight.x) == pytest.approx(0.5 * float(r @ r))
    robot = [k for k, nm in enumerate(tight_problem.variable_names) if nm in layout.names]
    assert set(np.flatnonzero(S)) == set(robot)  # the nuisance (socket centres) has no prior
    assert campaign_problem(layout, load_campaign(path, paper_robot), {}).lam == 0.0


def test_prior_scaling_by_kind(campaign):
    layout, _ = campaign
    names = list(layout.names[:4]) + ["point_s0_x"]
    S = prior_scaling(layout, names, {"length": 0.5, "angle": 0.002})
    want = [1 / 0.002 if layout.angle_mask[k] else 1 / 0.5 for k in range(4)] + [0.0]
    assert np.allclose(S, want)
    lengths = [k for k in range(4) if not layout.angle_mask[k]]
    assert lengths and np.allclose(prior_scaling(layout, names, {"angle": 0.002})[lengths], 0)  # no length prior


def test_mukca_tolerance():
    # MUKCa's 1e-4 x sum dp^2 against the mean of K squared distances: x K / sigma^2 gives rows dp / tol
    sigma, K = 1e-4, 60
    tol = mukca_tolerance(sigma, K)
    assert (K / sigma ** 2) * 1e-4 == pytest.approx(1 / tol ** 2)
    assert tol == pytest.approx(1.29e-3, rel=1e-2)


def test_study_fit_fields(tmp_path):
    root = Path(__file__).resolve().parents[2] / "problems"
    doc = yaml.safe_load((root / "mukca_panda_pivot.yaml").read_text())
    spec = parse_campaign_study(doc, root / "mukca_panda_pivot.yaml")
    fits = {f["label"]: f for f in spec.fits}
    assert fits["front + MUKCa prior"]["prior"] == {"length": 0.0013, "angle": 0.0013}
    assert fits["all but front + scale"]["params"] == "all,scale" and fits["front"]["prior"] == {}
    bad = dict(doc, fits=[dict(doc["fits"][0], prior={"length": -1.0})])
    with pytest.raises(ProblemError, match=r"fits\[0\]\.prior\.length"):
        parse_campaign_study(bad, root / "mukca_panda_pivot.yaml")
    bad = dict(doc, fits=[dict(doc["fits"][0], prior={"width": 1.0})])
    with pytest.raises(ProblemError, match=r"fits\[0\]\.prior.*unknown key"):
        parse_campaign_study(bad, root / "mukca_panda_pivot.yaml")


def test_prior_covariance_is_the_regularized_sandwich(campaign, paper_robot):
    layout, path = campaign
    problem = PriorCampaignProblem(layout, load_campaign(path, paper_robot), {"length": 0.05, "angle": 1e-4})
    res = fit_campaign(problem)
    # linearized at the solution: H = J^T J + S^2, Cov = H^-1 (J^T D J) H^-1 (one block noise each)
    _, J = problem.data_residual_and_jacobian(res.x)
    S = problem.regularization_scaling
    H = J.T @ J + np.diag(S ** 2)
    sig = res.uncertainty.sigma
    w = np.concatenate([np.full(b.n_obs * b.rows, sig[f"block {b.index + 1} {b.type.name}"] * float(b.weights.flat[0]))
                        for b in problem.campaign.blocks])
    Hi = np.linalg.inv(H)
    want = Hi @ (J.T * w ** 2) @ J @ Hi
    assert np.allclose(res.uncertainty.cov, want, rtol=1e-6, atol=1e-12 * np.abs(want).max())


def test_nested_f_test_chooses_a_needed_term(campaign, paper_robot, tmp_path):
    """The F test keeps extra unknowns that the data need and leaves out those they do not."""
    layout, path = campaign
    small = (NS(n_x=10, n_data=110), NS(cost=0.5 * 200.0))
    big = (NS(n_x=12, n_data=110), NS(cost=0.5 * 98.0))
    t = nested_f_test(small, big)
    assert t["df"] == [2, 98] and t["F"] == pytest.approx((102.0 / 2) / (98.0 / 98))
    assert t["p"] == pytest.approx(scipy.stats.f.sf(51.0, 2, 98)) and t["p"] < 1e-10
    # a campaign simulated without joint terms: fitting the robot's last joint-length errors or not
    sub = layout.subset(layout.names[:-2])
    problem = CampaignProblem(sub, load_campaign(path, paper_robot))
    res = fit_campaign(problem)
    p, r, test = choose_model(problem, res, layout, load_campaign(path, paper_robot), {}, 0.01, 100)
    assert test["kept"] and p.layout is layout and test["p"] < 1e-6  # the truth has them: needed
    assert test["df"][0] == p.n_x - problem.n_x > 0
    # the same with those errors 0 in the truth and seating noise: not needed, not kept
    dp = np.random.default_rng(3).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.5)
    dp[-2:] = 0.0
    path0, _ = simulate_campaign(layout, dp, RECIPES, tmp_path, noise=0.05, seed=9)
    problem = CampaignProblem(sub, load_campaign(path0, paper_robot))
    p, r, test = choose_model(problem, fit_campaign(problem), layout, load_campaign(path0, paper_robot), {}, 0.01, 100)
    assert not test["kept"] and p is problem and test["p"] > 0.01


def test_candidate_field(tmp_path):
    root = Path(__file__).resolve().parents[2] / "problems"
    doc = yaml.safe_load((root / "mukca_iiwa_pivot.yaml").read_text())
    spec = parse_campaign_study(doc, root / "mukca_iiwa_pivot.yaml")
    fit = next(f for f in spec.fits if f["label"] == "all but front + scale if selected")
    assert fit["candidate"] == {"params": "all,scale", "alpha": 0.01} and spec.fits[0]["candidate"] is None
    bad = dict(doc, fits=[dict(doc["fits"][0], candidate={"params": "all,scale", "alpha": 0})])
    with pytest.raises(ProblemError, match=r"fits\[0\]\.candidate\.alpha"):
        parse_campaign_study(bad, root / "mukca_iiwa_pivot.yaml")
