"""The learner subcommands: train / eval / plot / sweep smoke runs and bad input."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from eval.plot import group_curves, plot_runs, read_run, smooth
from learners.cli import parse_seeds, resolve_train_config
from learners.config import Config
from macmujoco.cli import main

REPO = Path(__file__).resolve().parents[1]
TINY_FLAGS = ["--backend", "abstract", "--grid-size", "4", "--horizon", "30",
              "--episodes", "10", "--eval-every", "5", "--checkpoint-every", "5",
              "--batch-size", "8", "--replay-capacity", "3000", "--eps-decay-episodes", "10",
              "--set", "mlp_sizes=[16]", "--set", "rnn_hidden=16", "--head-size", "16"]


def rows(run: Path) -> list[dict[str, str]]:
    with open(run / "metrics.csv", newline="") as f:
        return list(csv.DictReader(f))


def no_wall(rs: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rs]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """One tiny Dec run through the CLI, with its curve and video."""
    run = tmp_path_factory.mktemp("cli") / "dec"
    rc = main(["train", "--algo", "dec-hddrqn", *TINY_FLAGS, "--lr", "2e-3", "--seed", "0",
               "--out", str(run), "--quiet"])
    assert rc == 0
    return run


def test_help_does_not_import_torch():
    code = ("import sys; from macmujoco.cli import build_parser; build_parser(); "
            "print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip() == "False"
    helptext = subprocess.run([sys.executable, "-m", "macmujoco", "train", "--help"], cwd=REPO,
                              capture_output=True, text=True, check=True).stdout
    for flag in ("--resume", "--config", "--set", "--lr", "--trace-len", "--env-option"):
        assert flag in helptext


def test_train_writes_the_run_directory(trained):
    run = trained
    cfg = Config.from_dict(yaml.safe_load((run / "config.yaml").read_text()))
    assert (cfg.lr, cfg.rnn_hidden, cfg.mlp_sizes, cfg.grid_size, cfg.episodes) == \
        (2e-3, 16, (16,), 4, 10)
    assert len(rows(run)) == 10
    for name in ("curve.png", "final.mp4", "optimal.json"):
        assert (run / name).stat().st_size > 0
    # the dash-dot line value: the scripted optimal discounted return of 4x4 (gamma 0.95)
    opt = json.loads((run / "optimal.json").read_text())["discounted"]
    assert 80 < opt < 100
    import imageio.v2 as iio

    reader = iio.get_reader(run / "final.mp4")
    assert reader.count_frames() >= 2


def test_eval_runs_a_saved_policy(trained, tmp_path, capsys):
    report, video = tmp_path / "r.json", tmp_path / "v.mp4"
    rc = main(["eval", str(trained), "--episodes", "3", "--json", str(report),
               "--video", str(video)])
    assert rc == 0
    d = json.loads(report.read_text())
    assert d["episodes"] == 3 and len(d["discounted"]) == 3 and d["trained_episodes"] == 10
    assert all(1 <= t <= 30 for t in d["ticks"])
    assert d["mean_discounted"] == pytest.approx(np.mean(d["discounted"]))
    assert video.stat().st_size > 0
    assert "discounted return" in capsys.readouterr().out


def test_eval_bad_env_option_names_it(trained, capsys):
    assert main(["eval", str(trained), "--episodes", "1", "--env-option", "wheel_speed=3"]) == 2
    assert "wheel_speed" in capsys.readouterr().err


def test_plot_groups_runs_by_algo(trained, tmp_path):
    cen = tmp_path / "cen"
    assert main(["train", "--algo", "cen-ddrqn", *TINY_FLAGS, "--trace-len", "8",
                 "--out", str(cen), "--quiet", "--no-video", "--no-plot"]) == 0
    out = tmp_path / "curves.png"
    assert main(["plot", str(trained), str(cen), "--out", str(out)]) == 0
    assert out.stat().st_size > 0
    groups = group_curves([read_run(trained), read_run(cen)])
    assert sorted(g.config["algo"] for g in groups) == ["cen-ddrqn", "dec-hddrqn"]


def _fake_run(d: Path, seed: int, returns: list[float], algo: str = "dec-hddrqn") -> Path:
    d.mkdir(parents=True)
    Config(seed=seed, algo=algo).to_yaml(d / "config.yaml")
    with open(d / "metrics.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["episode", "eval_return"])
        for k, r in enumerate(returns):
            w.writerow([10 * (k + 1), r])
            w.writerow([10 * (k + 1) + 1, ""])  # a non-evaluation row
    return d


def test_smoothed_curve_ends_at_the_runs_end(tmp_path):
    """Two seeds of 15 evaluation points, one jumping to 81.0 in its last points and one
    staying near 8.7 (the case the full end window drew flat at ~24.5): the smoothed
    curve's last point is the mean of the two final returns."""
    flat = [8.7] * 15
    jump = [8.7] * 11 + [81.0] * 4
    a = _fake_run(tmp_path / "a", 0, flat)
    b = _fake_run(tmp_path / "b", 1, jump)
    (g,) = group_curves([read_run(a), read_run(b)])
    m = smooth(g.mean, 10)
    assert m[-1] == pytest.approx((8.7 + 81.0) / 2)
    assert m[0] == pytest.approx(8.7)
    assert m[-2] == pytest.approx(np.mean(g.mean[-3:]))


def test_mean_stderr_and_smoothing_by_hand(tmp_path):
    a = _fake_run(tmp_path / "a", 0, [0.0, 2.0, 4.0])
    b = _fake_run(tmp_path / "b", 1, [2.0, 2.0, 8.0, 9.0])  # longer: cut to the shortest
    c = _fake_run(tmp_path / "c", 0, [1.0, 1.0, 1.0], algo="cen-ddrqn")
    groups = {g.config["algo"]: g for g in group_curves([read_run(p) for p in (a, b, c)])}
    dec = groups["dec-hddrqn"]
    assert dec.episodes.tolist() == [10, 20, 30]
    assert dec.mean.tolist() == [1.0, 2.0, 6.0]
    assert dec.stderr == pytest.approx([1.0, 0.0, 2.0])  # std(ddof=1)/sqrt(2)
    assert len(dec.runs) == 2 and len(groups["cen-ddrqn"].runs) == 1
    assert smooth(np.array([0.0, 3.0, 6.0, 9.0]), 2).tolist() == [0.0, 1.5, 4.5, 7.5]
    ramp = smooth(np.arange(20.0), 10)
    assert ramp[10] == pytest.approx(np.mean(np.arange(5, 15)))
    # the window shrinks symmetrically at the ends: a linear ramp stays exact there
    assert ramp[[0, 1, 2, 17, 18, 19]].tolist() == pytest.approx([0, 1, 2, 17, 18, 19])
    out = plot_runs([tmp_path / "*"], tmp_path / "p.png", optimal=False)
    assert out.stat().st_size > 0
    with pytest.raises(ValueError, match=".png"):
        plot_runs([a], tmp_path / "p.jpg", optimal=False)
    with pytest.raises(FileNotFoundError, match="no run directories"):
        plot_runs([tmp_path / "nothing*"], tmp_path / "q.png")


def test_sweep_runs_seeds_in_spawned_processes(tmp_path, capsys):
    out = tmp_path / "sweep"
    rc = main(["sweep", "--seeds", "0-1", "--workers", "2", "--algo", "dec-hddrqn",
               *TINY_FLAGS, "--out", str(out)])
    assert rc == 0
    assert (out / "curves.png").stat().st_size > 0
    s0, s1 = rows(out / "seed_0"), rows(out / "seed_1")
    assert len(s0) == len(s1) == 10 and no_wall(s0) != no_wall(s1)
    assert "seed 0:" in capsys.readouterr().out
    # the spawned worker's run equals the same config trained in this process
    from learners.train import Trainer

    cfg = Config.from_dict(yaml.safe_load((out / "seed_0" / "config.yaml").read_text()))
    assert cfg.seed == 0 and cfg.torch_threads == 1
    Trainer(cfg, tmp_path / "here", progress=False, tensorboard=False).train()
    assert no_wall(rows(tmp_path / "here")) == no_wall(s0)
    # running the same sweep again resumes the finished seeds: nothing changes
    assert main(["sweep", "--seeds", "0-1", "--workers", "1", "--algo", "dec-hddrqn",
                 *TINY_FLAGS, "--out", str(out)]) == 0
    assert no_wall(rows(out / "seed_0")) == no_wall(s0)


def test_resume_through_the_cli(tmp_path):
    run = tmp_path / "r"
    assert main(["train", "--algo", "dec-hddrqn", *TINY_FLAGS, "--out", str(run), "--quiet",
                 "--no-video", "--no-plot"]) == 0
    before = no_wall(rows(run))
    assert main(["train", "--resume", str(run), "--episodes", "15", "--quiet", "--no-video",
                 "--no-plot"]) == 0
    after = no_wall(rows(run))
    assert len(after) == 15 and after[:10] == before


@pytest.mark.parametrize("argv, needle", [
    (["train", "--set", "foo=1"], "foo"),
    (["train", "--lr", "abc"], "lr"),
    (["train", "--set", "mlp_sizes=[a]"], "mlp_sizes"),
    (["train", "--config", "no_such_preset"], "no_such_preset"),
    (["train", "--env-option", "speed"], "key=value"),
    (["train", "--resume", "/nonexistent/run"], "run directory '/nonexistent/run' does not exist"),
    (["eval", "/nonexistent/run"], "run directory '/nonexistent/run' does not exist"),
    (["eval", str(REPO / "tests")], "no checkpoint in"),
    (["sweep", "--seeds", "5-2"], "--seeds"),
    (["sweep", "--seeds", "0-1", "--seed", "3"], "not --seed"),
    (["sweep", "--seeds", "0-1", "--set", "seed=3"], "not --seed"),
    (["sweep", "--seeds", "0,x"], "0-39, 0,3,5 or 7"),
    (["sweep", "--grid", "seed=1,2"], "--seeds"),
    (["sweep", "--grid", "lrr=1,2"], "lrr"),
    (["sweep", "--grid", "lr=1e-3,1e-3"], "distinct"),
    (["sweep", "--address", "auto"], "--launcher ray"),
    (["sweep", "--launcher", "ray", "--cpus-per-run", "0"], "--cpus-per-run"),
    (["plot", "/nonexistent/run", "--out", "x.png"], "no run directories"),
])
def test_bad_input_gives_an_error_naming_it(argv, needle, capsys):
    assert main(argv) == 2
    assert needle in capsys.readouterr().err


def parse_error(capsys, *argv: str) -> str:
    """The stderr of a command line the parser refuses (exit code 2)."""
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    assert exc.value.code == 2
    return capsys.readouterr().err


def test_unknown_algorithm_is_refused_by_the_parser_in_one_line(capsys):
    err = parse_error(capsys, "train", "--algo", "qmix")
    assert err.count("\n") == 1 and "usage" not in err
    assert err.startswith("macmujoco train: error: argument --algo: invalid choice: 'qmix'")
    assert all(algo in err for algo in ("dec-hddrqn", "cen-ddrqn", "dec-hdrqn"))


@pytest.mark.parametrize("argv, flag, value, minimum", [
    (["eval", "runs/x", "--episodes", "-5"], "--episodes", "-5", 1),
    (["rollout", "BoxPushing-v0", "--episodes", "-5"], "--episodes", "-5", 1),
    (["train", "--episodes", "-5"], "--episodes", "-5", 1),
    (["train", "--episodes", "1.5"], "--episodes", "1.5", 1),
    (["sweep", "--workers", "0"], "--workers", "0", 1),
    (["plot", "runs/x", "--smooth", "0"], "--smooth", "0", 1),
    (["eval", "runs/x", "--seed", "-1"], "--seed", "-1", 0),
    (["controller", "run", "turn", "--max-ticks", "0"], "--max-ticks", "0", 1),
])
def test_integer_flags_share_one_check_and_wording(argv, flag, value, minimum, capsys):
    err = parse_error(capsys, *argv)
    prog = " ".join(["macmujoco", argv[0], *(["run"] if argv[0] == "controller" else [])])
    assert err == (f"{prog}: error: argument {flag}: {value} is not an integer "
                   f">= {minimum}\n")


def test_resume_keeps_the_runs_output_choices(tmp_path):
    run = tmp_path / "r"
    assert main(["train", "--algo", "dec-hddrqn", *TINY_FLAGS, "--out", str(run), "--quiet",
                 "--no-video", "--no-plot"]) == 0
    assert json.loads((run / "outputs.json").read_text()) == {"plot": False, "video": False}
    assert main(["train", "--resume", str(run), "--episodes", "12", "--quiet"]) == 0
    assert not (run / "final.mp4").exists() and not (run / "curve.png").exists()
    # a flag given on resume wins, and is what the next resume keeps
    assert main(["train", "--resume", str(run), "--episodes", "14", "--quiet", "--plot"]) == 0
    assert (run / "curve.png").exists() and not (run / "final.mp4").exists()
    assert json.loads((run / "outputs.json").read_text()) == {"plot": True, "video": False}
    assert len(rows(run)) == 14


def test_train_init_from_a_saved_run(trained, tmp_path):
    run = tmp_path / "warm"
    assert main(["train", "--algo", "dec-hddrqn", *TINY_FLAGS, "--lr", "2e-3",
                 "--init-from", str(trained), "--episodes", "10", "--out", str(run),
                 "--quiet", "--no-video", "--no-plot"]) == 0
    assert yaml.safe_load((run / "config.yaml").read_text())["init_from"] == str(trained)


def test_resume_refuses_config_changes(trained, capsys):
    assert main(["train", "--resume", str(trained), "--lr", "0.1"]) == 2
    assert "lr" in capsys.readouterr().err


def test_config_resolution():
    # no arguments: the README's main job (the quick preset)
    cfg, name = resolve_train_config([])
    assert name == "quick" and cfg == Config.from_yaml("quick")
    # --algo alone picks the authors' preset of that algorithm
    cfg, name = resolve_train_config(["--algo", "cen-ddrqn-uncond", "--grid-size", "6"])
    assert name == "boxpushing_cen" and cfg.algo == "cen-ddrqn-uncond" and cfg.grid_size == 6
    assert cfg.gamma == 0.98 and cfg.batch_size == 128
    # --config, then flags, then --set, then --env-option
    cfg, _ = resolve_train_config(["--config", "warehouse_cen", "--lr", "1e-4", "--set",
                                     "lr=2e-4", "--env-option", "turtlebot_speed=0.8"])
    assert cfg.lr == 2e-4 and cfg.env_options == {"turtlebot_speed": 0.8}
    assert parse_seeds("0-3") == [0, 1, 2, 3] and parse_seeds("0,5") == [0, 5]
    assert parse_seeds("7") == [7] and parse_seeds("0-2,9") == [0, 1, 2, 9]
    # no preset for this pair: Cen still gets no hysteresis, Dec the authors' ramp
    cfg, _ = resolve_train_config(["--env", "CaptureTarget-v0", "--algo", "cen-ddrqn"])
    assert cfg.algo == "cen-ddrqn" and cfg.hysteresis_schedule == (1.0, 1.0)
    cfg, _ = resolve_train_config(["--env", "CaptureTarget-v0", "--algo", "dec-hddrqn"])
    assert cfg.hysteresis_schedule == (0.2, 0.4)


def test_eval_on_the_other_backend_with_sub_tick_video(trained, tmp_path):
    """A policy trained on the abstract grid runs in MuJoCo physics (same agents/obs/actions)."""
    report, video = tmp_path / "m.json", tmp_path / "m.mp4"
    assert main(["eval", str(trained), "--backend", "mujoco", "--episodes", "1",
                 "--env-option", "render_size=[160,160]", "--json", str(report),
                 "--video", str(video)]) == 0
    d = json.loads(report.read_text())
    assert d["backend"] == "mujoco" and d["env"] == "BoxPushing-v0" and len(d["ticks"]) == 1
    import imageio.v2 as iio

    # frames inside every decision tick: more frames than ticks + the held last second
    reader = iio.get_reader(video)
    fps = reader.get_meta_data()["fps"]
    assert reader.count_frames() > d["ticks"][0] + fps


def test_eval_with_a_changed_env_option(tmp_path):
    run = tmp_path / "wh"
    assert main(["train", "--env", "WarehouseToolDelivery-v0", "--algo", "cen-ddrqn",
                 "--episodes", "2", "--eval-every", "1", "--horizon", "40", "--batch-size", "2",
                 "--set", "mlp_sizes=[16]", "--rnn-hidden", "16", "--head-size", "16",
                 "--replay-capacity", "400", "--out", str(run), "--quiet", "--no-video",
                 "--no-plot"]) == 0
    report = tmp_path / "r.json"
    assert main(["eval", str(run), "--episodes", "2", "--env-option", "turtlebot_speed=0.8",
                 "--json", str(report)]) == 0
    d = json.loads(report.read_text())
    assert d["env_options"] == {"turtlebot_speed": 0.8} and d["env"] == "WarehouseToolDelivery-v0"


def test_eval_under_domain_randomisation(trained, tmp_path):
    """``--env-option randomize=...`` evaluates the policy in a randomised MuJoCo env."""
    report = tmp_path / "rand.json"
    assert main(["eval", str(trained), "--backend", "mujoco", "--episodes", "1",
                 "--env-option", "randomize=default,mass:0.9-1.1", "--json", str(report)]) == 0
    d = json.loads(report.read_text())
    assert d["env_options"]["randomize"] == "default,mass:0.9-1.1" and len(d["ticks"]) == 1


def test_sweep_plan_of_a_grid(tmp_path):
    from learners.sweep import parse_grid, plan

    grid = parse_grid(["lr=1e-3,6e-4", "mlp_sizes=[64,64],[32]"])
    assert grid == [("lr", ["1e-3", "6e-4"]), ("mlp_sizes", ["[64,64]", "[32]"])]
    runs = plan(Config(), [0, 3], tmp_path, grid)
    assert len(runs) == 8
    assert runs[0].run_dir == tmp_path / "lr=1e-3,mlp_sizes=_64,64_" / "seed_0"
    assert runs[-1].run_dir == tmp_path / "lr=6e-4,mlp_sizes=_32_" / "seed_3"
    assert (runs[-1].cfg.lr, runs[-1].cfg.mlp_sizes, runs[-1].cfg.seed) == (6e-4, (32,), 3)
    assert runs[-1].label == "lr=6e-4,mlp_sizes=[32] seed 3"
    assert [r.run_dir for r in plan(Config(), [1], tmp_path)] == [tmp_path / "seed_1"]
    with pytest.raises(ValueError, match="lr"):
        plan(Config(), [0], tmp_path, parse_grid(["lr=abc,1e-3"]))
