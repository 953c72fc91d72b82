"""A study's honest resume and provenance, the multi-fidelity protocol and the one shape of
best.json: ``agents.optuna_search`` run in this process on a reduced scenario (one cab car per
trainset, 0.1 s, the small config)."""

from __future__ import annotations

import csv
import json

import pytest

from agents import optuna_search

CAR = "[{name: A1, type: cab_car}]"
TINY = ["--config", "small", "--set", f"trainsets.moving.cars={CAR}", "--set", f"trainsets.standing.cars={CAR}",
        "--set", "scenario.end_time=0.1", "--no-plots", "--no-progress"]
PROVENANCE = ("config_hash", "fidelity", "model_fingerprint", "crash_env_version")


def search(out, *args: str, fidelity: str = "fast") -> dict:
    return optuna_search.run(optuna_search.parse_args(["--out", str(out), "--fidelity", fidelity, *TINY, *args]))


def rows(out) -> list[dict]:
    with open(out / "trials.csv", newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def designs(out) -> list[tuple]:
    return [(r["number"], r["tube_force"], r["anti_climber_force"], r["intermediate_overload"], r["tcss"])
            for r in rows(out) if r["state"] == "COMPLETE"]


@pytest.mark.parametrize("sampler", ["random", "tpe"])
def test_an_interrupted_study_resumed_to_the_same_total_has_the_uninterrupted_designs(tmp_path, sampler):
    common = ["--sampler", sampler, "--n-startup", "2", "--seed", "3"]
    search(tmp_path / "whole", *common, "--n-trials", "6")
    search(tmp_path / "parts", *common, "--n-trials", "2")
    search(tmp_path / "parts", *common, "--n-trials", "4")
    search(tmp_path / "parts", *common, "--n-trials", "6")
    whole, parts = designs(tmp_path / "whole"), designs(tmp_path / "parts")
    assert len(whole) == 6 and parts == whole
    assert len({d[1:4] for d in whole}) == 6  # no design replayed
    seeds = [r["sampler_seed"] for r in rows(tmp_path / "parts")]
    assert seeds == [str(optuna_search.trial_seed(3, n)) for n in range(6)]
    # the resumed trials name the command that ran them
    assert [r["command"].split("--n-trials ")[1].split()[0] for r in rows(tmp_path / "parts")] == \
        ["2", "2", "4", "4", "6", "6"]


@pytest.mark.no_kernels  # Optuna alone
def test_the_trial_seeded_sampler_continues_instead_of_replaying():
    """The same property on Optuna alone, for every sampler the search offers (cheap objective)."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)

    def objective(t):
        x, y = t.suggest_float("x", -3, 3), t.suggest_float("y", 0.1, 10, log=True)
        v = (x - 1) ** 2 + (y - 2) ** 2 + (t.suggest_categorical("c", ["a", "b"]) == "a")
        return (v, x * x + y) if t.study._is_multi_objective() else v

    def trials(name, totals, make=optuna_search.trial_seeded_sampler):
        storage = optuna.storages.InMemoryStorage()
        optuna.create_study(study_name="s", storage=storage, directions=["minimize"] * (2 if name == "nsga2" else 1))
        for n in totals:
            study = optuna.load_study(study_name="s", storage=storage,
                                      sampler=make(name, 0, n_startup=3, population=4))
            study.optimize(objective, n_trials=n - len(study.trials))
        return [t.params for t in study.trials]

    for name in optuna_search.SAMPLERS:
        whole = trials(name, [10])
        assert trials(name, [4, 10]) == whole, name
        assert trials(name, [1, 5, 10]) == whole, name
    replayed = trials("random", [4, 8], make=optuna_search.make_sampler)  # a sampler seeded per process replays
    assert replayed[4:] == replayed[:4]


def test_a_resume_with_another_fidelity_or_config_is_refused_before_any_simulation(tmp_path, monkeypatch):
    out = tmp_path / "s"
    search(out, "--sampler", "random", "--n-trials", "1", fidelity="paper")
    import crash_env.simulation

    def no_simulation(*a, **k):
        raise AssertionError("a refused resume simulated")

    monkeypatch.setattr(crash_env.simulation, "simulate", no_simulation)
    monkeypatch.setattr(crash_env.simulation, "simulate_batch", no_simulation)
    with pytest.raises(SystemExit) as exc:
        search(out, "--sampler", "random", "--n-trials", "2")
    msg = str(exc.value)
    assert "fidelity: stored 'paper', this run 'fast'" in msg and "config_hash: stored '" in msg
    assert "--study-name or --out" in msg
    with pytest.raises(SystemExit, match=r"config_hash: stored '\w+', this run '\w+'") as exc:
        search(out, "--sampler", "random", "--n-trials", "2", "--set", "scenario.end_time=0.09", fidelity="paper")
    assert "fidelity:" not in str(exc.value)  # only what differs
    with pytest.raises(SystemExit, match="seed: stored 0, this run 1"):
        search(out, "--sampler", "random", "--n-trials", "2", "--seed", "1", fidelity="paper")
    assert len(rows(out)) == 1


def test_a_study_made_by_other_code_is_refused(tmp_path):
    import optuna

    out = tmp_path / "s"
    search(out, "--sampler", "random", "--n-trials", "1")
    study = optuna.load_study(study_name="random-table4", storage=f"sqlite:///{out / 'study.db'}")
    study.set_user_attr("model_fingerprint", "0123456789ab")
    with pytest.raises(SystemExit, match="model_fingerprint: stored '0123456789ab', this run '"):
        search(out, "--sampler", "random", "--n-trials", "2")


def test_outputs_record_their_provenance_and_best_json_is_the_printed_summary(tmp_path, capsys):
    from crash_env.studies import model_fingerprint

    out = tmp_path / "s"
    optuna_search.main(["--out", str(out), "--fidelity", "fast", *TINY, "--sampler", "random", "--n-trials", "2"])
    printed = json.loads(capsys.readouterr().out)
    best = json.loads((out / "best.json").read_text())
    assert set(best) == set(printed) | {"result"}
    assert {k: v for k, v in best.items() if k != "result"} == printed
    assert best["best_design"] == printed["best_design"] and best["resimulated_tcss"] == best["best_values"][0]
    prov = best["provenance"]
    assert prov["fidelity"] == "fast" and prov["model_fingerprint"] == model_fingerprint()
    assert prov["seeds"] == 0 and prov["command"].startswith("python -m agents.optuna_search --out ")
    assert "--fidelity fast" in prov["command"]
    for r in rows(out):
        assert {k: r[k] for k in PROVENANCE} == {k: str(prov[k]) for k in PROVENANCE}
        assert r["seed"] == "0" and r["sampler_seed"] and r["command"] == prov["command"]


def test_search_fast_confirm_the_top_k_at_paper(tmp_path):
    import crash_env

    out = tmp_path / "s"
    summary = search(out, "--sampler", "random", "--n-trials", "5", "--confirm-top", "3")
    with open(out / "confirmed.csv", newline="", encoding="utf-8") as fh:
        confirmed = list(csv.DictReader(fh))
    assert len(confirmed) == 3 and [r["rank"] for r in confirmed] == ["1", "2", "3"]
    by_number = {r["number"]: float(r["tcss"]) for r in rows(out)}
    fast = [float(r["tcss_fast"]) for r in confirmed]
    assert fast == sorted(by_number.values())[:3]  # the three best, scores as the search found them
    assert all(by_number[r["number"]] == float(r["tcss_fast"]) for r in confirmed)
    assert all(r["fidelity"] == "fast" and r["config_hash_paper"] != r["config_hash"] for r in confirmed)
    paper = [float(r["tcss_paper"]) for r in confirmed]
    assert paper != fast  # another fidelity, other numbers
    from scipy.stats import spearmanr

    conf = summary["confirm"]
    assert conf["k"] == 3 and conf["fidelity"] == "paper" and conf["n_ranked"] == 3
    assert conf["spearman"] == pytest.approx(spearmanr(fast, paper).statistic, abs=0)
    assert conf["best_tcss_paper"] == min(paper)
    assert json.loads((out / "best.json").read_text())["confirm"] == conf
    # the paper scores are those of a paper problem
    p = crash_env.problem("small", "table4", overrides={**_tiny_overrides(), "integration.fidelity": "paper"})
    design = {k: v for k, v in json.loads((out / "best.json").read_text())["confirm"]["best_design_paper"].items()}
    assert p.simulate(design).tcss == conf["best_tcss_paper"]


def _tiny_overrides() -> dict:
    car = [{"name": "A1", "type": "cab_car"}]
    return {"trainsets.moving.cars": car, "trainsets.standing.cars": car, "scenario.end_time": 0.1}


def test_fidelity_flags_are_refused_when_they_disagree(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        optuna_search.parse_args(["--fidelity", "fast", "--set", "integration.fidelity=paper", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "--fidelity fast and --set integration.fidelity=paper: two fidelities" in capsys.readouterr().err
    args = optuna_search.parse_args(["--fidelity", "fast", "--set", "integration.fidelity=fast", "--out", str(tmp_path)])
    assert optuna_search._overrides(args) == {"integration.fidelity": "fast"}
    with pytest.raises(SystemExit, match="already runs at fidelity 'paper'"):
        search(tmp_path / "p", "--n-trials", "1", "--confirm-top", "2", fidelity="paper")


SB3_TINY = ("env.overrides={trainsets.moving.cars: " + CAR + ", trainsets.standing.cars: " + CAR
            + ", scenario.end_time: 0.1}")


def test_train_sb3_fidelity_flag_and_the_run_folder_records_its_provenance(tmp_path):
    pytest.importorskip("stable_baselines3")
    from agents import train_sb3

    with pytest.raises(SystemExit, match="--fidelity fast and env.overrides.integration.fidelity=paper"):
        train_sb3.load_settings(None, ["env.overrides={integration.fidelity: paper}"], fidelity="fast")
    out = tmp_path / "ppo"
    argv = [str(optuna_search.Path(__file__).resolve().parents[2] / "configs" / "agents" / "ppo.yaml"),
            "--fidelity", "fast", "--timesteps", "4", "--n-envs", "2", "--set", SB3_TINY,
            "--set", "training.eval_freq=0", "--set", "training.checkpoint_freq=0",
            "--set", "hyperparameters.n_steps=2", "--set", "hyperparameters.batch_size=4", "--out", str(out)]
    assert train_sb3.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    prov = json.loads((out / "provenance.json").read_text())
    assert summary["provenance"] == {k: v for k, v in prov.items() if k != "settings"}
    assert prov["fidelity"] == "fast" and prov["seeds"] == {"training": 0, "eval": 10000}
    assert prov["command"].startswith("python -m agents.train_sb3 ") and "--fidelity fast" in prov["command"]
    assert prov["settings"]["env"]["overrides"]["integration.fidelity"] == "fast"
    with open(out / "designs.csv", newline="", encoding="utf-8") as fh:
        logged = list(csv.DictReader(fh))
    assert logged and all({k: r[k] for k in PROVENANCE} == {k: str(prov[k]) for k in PROVENANCE}
                          and r["seed"] == "0" and r["command"] == prov["command"] for r in logged)


def test_evaluate_fidelity_flag_and_provenance(tmp_path, capsys):
    from agents import evaluate

    with pytest.raises(SystemExit):
        evaluate.main(["--fidelity", "paper", "--set", "integration.fidelity=fast", "--out", str(tmp_path)])
    assert "two fidelities" in capsys.readouterr().err
    out = tmp_path / "eval"
    assert evaluate.main(["--methods", "random", "--budget", "2", "--seeds", "0", "1", "--fidelity", "fast",
                          *TINY[:-2], "--out", str(out)]) == 0
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["fidelity"] == "fast" and prov["seeds"] == [0, 1] and "--fidelity fast" in prov["command"]
    assert prov["env"]["overrides"]["integration.fidelity"] == "fast"
    with open(out / "curves.csv", newline="", encoding="utf-8") as fh:
        assert all(r["fidelity"] == "fast" and r["config_hash"] == prov["config_hash"] for r in csv.DictReader(fh))
