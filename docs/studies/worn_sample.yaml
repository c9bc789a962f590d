# A sample of the worn wheelset (params/flange_worn.yaml) with toleranced wear and creep:
#   hopf-wheelset study run docs/studies/worn_sample.yaml --params params/flange_worn.yaml --out DIR
# (issue 23). Laws: p3 log-normal about its nominal 2e6 s^-2 (ln 2e6 = 14.5087; sigma 0.3 is
# about +-30 %), bounded to the range the flanged branch is followed in; the flange stiffness
# uniform over 5e6..3e7 N/m; the creep coefficient normal, 13.35 MN +- 10 %, bounded below.
study:
  operating_speeds: [2.7, 3.0]        # m/s
  sample:
    sampler: latin_hypercube          # or monte_carlo, halton
    count: 200                        # 2000 for the issue's estimate (about 10x as long)
    seed: 1
    distributions:
      - {parameter: p3, law: log_normal, mu: 14.5087, sigma: 0.3, lower: 1.0e5, upper: 5.0e6}
      - {parameter: flange_stiffness, law: uniform, low: 5.0e6, high: 3.0e7}
      - {parameter: creep_coefficient, law: normal, mean: 1.335e7, sd: 1.335e6, lower: 8.0e6}
