# The smallest meaningful scenario, for tests and plumbing: the paper's parameters
# (configs/paper.yaml) with one cab car per trainset and 0.1 s simulated, the heading interface's
# collision (the heading couplers' buffer stage and the start of their collapse tubes). About
# 0.05 s a run once compiled. A smoke-test config, not a proxy of paper for design search
# (docs/benchmark.md); tests shorten or vary it through overrides.
extends: paper.yaml
name: tiny-48kmh-1car

trainsets:
  moving:
    cars:
      - {name: A1, type: cab_car}
  standing:
    cars:
      - {name: A1, type: cab_car}

scenario:
  end_time: 0.1
