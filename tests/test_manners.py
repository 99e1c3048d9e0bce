"""The newcomer's rough edges of issue 24: a Scene wherever a scene name is taken, one printing of
a growth rate that does not exist, and solve messages that agree with their Stats."""
import re

import numpy as np
import pytest

import meicp
from meicp import InputError, physics, scenes
from meicp._cli import main
from meicp._text import NO_GROWTH, growth_text


def test_a_scene_stands_for_its_name():
    scene = scenes.build("layer-in-matrix", nx=12, rows_below=2, rows_above=2)
    again = scenes.build(scene, shortening=0.1)           # its parameters, one replaced
    assert again.params["shortening"] == 0.1 and again.params["nx"] == 12
    assert len(again.points) == len(scene.points)
    assert scenes.parameters(scene) == scenes.parameters("layer-in-matrix")
    assert scenes.describe(scene) == scenes.describe("layer-in-matrix")
    by_name = physics.critical_shortening_eicp("layer-in-matrix", nx=12, rows_below=2,
                                               rows_above=2)
    assert physics.critical_shortening_eicp(scene) == pytest.approx(by_name, rel=1e-9)


def test_a_scene_made_by_hand_is_taken_as_it_is_and_says_what_it_lacks():
    hand = scenes.Scene("triangle", [[0, 0], [1, 0], [0.5, 0.8]], [0, 0, 0], 1.5,
                        fixed=[0, 1, 3])
    assert scenes.build(hand) is hand
    with pytest.raises(InputError, match="made by hand.*shortening"):
        scenes.build(hand, shortening=0.1)
    with pytest.raises(InputError, match="made by hand"):
        scenes.parameters(hand)
    with pytest.raises(InputError, match="a scene is a name"):
        scenes.parameters(3)


def test_a_growth_rate_that_does_not_exist_prints_the_same_everywhere(capsys):
    assert growth_text(float("nan")) == NO_GROWTH and growth_text(0.5) == "0.5"
    assert main(["-q", "solve", "seed-16"]) == 0
    assert f"growth rate: {NO_GROWTH}" in capsys.readouterr().out
    from meicp.sweep import _command
    assert "growth_text(r[\"growth_rate\"])" in open(_command.__file__).read()


def test_the_start_set_names_its_starts_and_the_iterations_add_up():
    problem = scenes.build("seed-16").problem()
    sol = meicp.solve(problem, method="spg")
    assert "start: x0" not in sol.message and "start: projected top eigenvector" in sol.message
    total = re.search(r"(\d+) iterations in all", sol.message)
    assert total and int(total.group(1)) == sol.nit, sol.message
    assert len(sol.stats.starts) > 1
    given = meicp.solve(problem, method="spg", x0=np.ones(problem.n))
    assert "start: x0" in given.message and "in all" not in given.message
    randoms = meicp.solve(problem, method="spg", starts=3, seed=1)
    assert int(re.search(r"(\d+) iterations in all", randoms.message).group(1)) == randoms.nit
