# Reduced scenario for the study tests: configs/tiny.yaml (the paper's parameters with one cab car
# per trainset) with 0.15 s simulated (covers the heading couplers' buffer and tube stages); about
# 0.15 s per case.
extends: ../../configs/tiny.yaml
name: studies-test-1car-0.15s

scenario:
  end_time: 0.15
