import math

import pytest

from helpers import FIGURE6_HEADER
from roadevo.analysis import tables

HEADER = "agent,run,generation,trial,scene,road_kind,bound_or_angle,first,heading,success,tiles_reached,tiles_traversed_pct,steps\n"

# Hand-made: agent 2-10 succeeds in 2 of 4 trials and fails at 10 % and 30 % (mean 20, population
# std 10); 6-20 succeeds in 3 of 4 and fails once at 40 % (40 ± 0); 6-30 ties 2-10 at 50 % with
# failures at 50 % and 70 % (60 ± 10), so it ranks above it; 2-40 never fails.
ROWS = """\
2-10,2,10,0,1,random,20,left,-45,1,26,100,400
2-10,2,10,1,2,bend,40,right,0,1,26,100,410
2-10,2,10,2,3,straight,0,,22.5,0,2,10,30
2-10,2,10,3,1,bend,40,left,45,0,7,30,80
6-20,6,20,0,1,random,20,left,-45,1,26,100,400
6-20,6,20,1,2,bend,40,right,0,1,26,100,410
6-20,6,20,2,3,straight,0,,22.5,1,26,100,450
6-20,6,20,3,1,bend,40,left,45,0,10,40,90
6-30,6,30,0,1,random,20,left,-45,0,13,50,200
6-30,6,30,1,2,bend,40,right,0,1,26,100,410
6-30,6,30,2,3,straight,0,,22.5,1,26,100,450
6-30,6,30,3,1,bend,40,left,45,0,18,70,90
2-40,2,40,0,1,random,20,left,-45,1,26,100,400
2-40,2,40,1,2,bend,40,right,0,1,26,100,410
2-40,2,40,2,3,straight,0,,22.5,1,26,100,450
2-40,2,40,3,1,bend,40,left,45,1,26,100,420
"""


@pytest.fixture
def test1_csv(tmp_path):
    p = tmp_path / "test1.csv"
    p.write_text(HEADER + ROWS)
    return p


def test_table2_columns_from_a_hand_made_csv(test1_csv, tmp_path):
    rows = tables.read_trials_csv(test1_csv)
    s = tables.summarise_agents(rows)
    assert [x.agent for x in s] == ["2-40", "6-20", "6-30", "2-10"]
    by = {x.agent: x for x in s}
    assert (by["2-10"].success_pct, by["2-10"].mean_distance, by["2-10"].std_distance) == (50.0, 20.0, 10.0)
    assert (by["6-20"].success_pct, by["6-20"].mean_distance, by["6-20"].std_distance) == (75.0, 40.0, 0.0)
    assert (by["6-30"].mean_distance, by["6-30"].std_distance) == (60.0, 10.0)
    assert by["2-40"].success_pct == 100.0 and math.isnan(by["2-40"].mean_distance)
    assert (by["2-10"].run, by["2-10"].generation, by["2-10"].trials, by["2-10"].successes) == ("2", 10, 4, 2)
    md = tables.table2_markdown(s[:3])
    assert md.splitlines()[0] == "| Run-Gen. | Success % | Mean distance | Std. dev. |"
    assert md.splitlines()[2] == "| 2-40 | 100.00 | – | – |"
    assert md.splitlines()[4] == "| 6-30 | 50.00 | 60.00 | 10.00 |"
    assert len(md.splitlines()) == 5
    tables.write_table2(s, tmp_path / "t2.md", tmp_path / "t2.csv")
    lines = (tmp_path / "t2.csv").read_text().splitlines()
    assert lines[0] == "rank,run_gen,success_pct,mean_distance,std_dev,trials,failed_trials"
    assert lines[1] == "1,2-40,100,,,4,0"
    assert lines[4] == "4,2-10,50,20,10,4,2"
    assert "failed trials" in (tmp_path / "t2.md").read_text()


def test_best_per_run_and_figure4_data(test1_csv):
    rows = tables.read_trials_csv(test1_csv)
    best = tables.best_per_run(tables.summarise_agents(rows))
    assert [b.agent for b in best] == ["2-40", "6-20"]
    data = tables.figure4_data(rows, ["2-10"])
    cells = {(d["factor"], d["category"]): (d["trials"], d["successes"], d["success_pct"]) for d in data}
    assert cells[("scene", "scene 1")] == (2, 1, 50.0)
    assert cells[("scene", "scene 3")] == (1, 0, 0.0)
    assert cells[("road", "bend 40°")] == (2, 1, 50.0)
    assert cells[("road", "straight")] == (1, 0, 0.0)
    assert cells[("heading", "-45°")] == (1, 1, 100.0)
    assert [d["category"] for d in data if d["factor"] == "road"] == ["random ±20°", "bend 40°", "straight"]
    assert [d["category"] for d in data if d["factor"] == "heading"] == ["-45°", "0°", "22.5°", "45°"]
    assert {d["agent"] for d in data} == {"2-10"}


def test_best_agent_follows_table2_order_and_splits_by_scene(test1_csv):
    rows = tables.read_trials_csv(test1_csv)
    top, per_scene = tables.best_agent(rows)
    assert top.agent == "2-40" and per_scene == {1: 100.0, 2: 100.0, 3: 100.0}
    # without 2-40 and 6-20, the 50 % tie goes to 6-30 (failures at 60 % mean against 20 %)
    top, per_scene = tables.best_agent([r for r in rows if r["agent"] in ("2-10", "6-30")])
    assert top.agent == "6-30" and per_scene == {1: 0.0, 2: 100.0, 3: 100.0}
    top, per_scene = tables.best_agent([r for r in rows if r["agent"] == "2-10"])
    assert per_scene == {1: 50.0, 2: 100.0, 3: 0.0}
    assert tables.best_agent([]) is None


def test_success_by_scene_per_agent_is_every_agents_success_by_scene(test1_csv):
    rows = tables.read_trials_csv(test1_csv)
    per_agent = tables.success_by_scene_per_agent(rows)
    assert list(per_agent) == list(dict.fromkeys(r["agent"] for r in rows))
    assert per_agent == {agent: tables.success_by_scene(rows, agent) for agent in per_agent}
    assert per_agent["2-10"] == {1: 50.0, 2: 100.0, 3: 0.0}
    assert tables.success_by_scene(rows, "no-such-agent") == {} and tables.success_by_scene_per_agent([]) == {}


def test_figure6_data_stacks_the_two_orderings():
    rows = []
    # agent a: grass road on sand ground 3 of 4, sand on grass 1 of 4; sand/asphalt3 only one way
    for k, (road, ground, success) in enumerate(
        [("grass", "sand", 1)] * 3 + [("grass", "sand", 0)] + [("sand", "grass", 1)] + [("sand", "grass", 0)] * 3
        + [("asphalt3", "sand", 1)] * 2
    ):
        rows.append({"agent": "a", "road_texture": road, "ground_texture": ground, "success": success})
    data = tables.figure6_data(rows)
    assert [d["label"] for d in data] == ["a/G/S", "a/S/T3"]
    gs = data[0]
    assert (gs["a_on_b_success_pct"], gs["b_on_a_success_pct"]) == (75.0, 25.0)
    assert (gs["dark_portion"], gs["light_portion"], gs["mean_success"]) == (3 / 8, 1 / 8, 0.5)
    st = data[1]  # sand before asphalt3 in the paper's order, though only asphalt3-on-sand was run
    assert (st["texture_a"], st["texture_b"], st["a_on_b_trials"], st["b_on_a_trials"]) == ("sand", "asphalt3", 0, 2)
    assert math.isnan(st["a_on_b_success_pct"]) and st["light_portion"] == 1.0
    assert ",".join(gs) + "\n" == FIGURE6_HEADER  # the scripts' tests hand-make files with this header


def test_bad_trials_files_name_the_file_and_column(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("agent,run,success\n")
    with pytest.raises(tables.TrialsFileError, match=r"t\.csv: missing column 'generation'"):
        tables.read_trials_csv(p)
    p.write_text(HEADER + ROWS.splitlines()[0].replace(",400", ",lots") + "\n")
    with pytest.raises(tables.TrialsFileError, match=r"line 2, column 'steps'.*'lots'"):
        tables.read_trials_csv(p)
    with pytest.raises(tables.TrialsFileError, match="not found"):
        tables.read_trials_csv(tmp_path / "none.csv")
