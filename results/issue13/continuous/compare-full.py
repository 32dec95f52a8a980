#!/usr/bin/env python3
"""Compares a full `gairl experiment continuous --out EXP` (5 seeds, both tasks) with the
committed CLI grid: every expert (side-by-side/) and every BC, GAIRL, MixGan and OptionGan
run (continuous/runs/): the evaluations (BC: its mean-action one and training MSE) and,
for the experts and the three methods, log.csv without its wall-time column.
  python3 results/issue13/continuous/compare-full.py EXP   (from the repository root)"""
import csv, json, sys
R, E = 'results/issue13', sys.argv[1]
j = lambda p: json.load(open(p))
def log(p):
    return [{k: v for k, v in r.items() if k != 'wall_time_s'} for r in csv.DictReader(open(p))]
same = diff = 0
def check(name, a, b):
    global same, diff
    if a == b: same += 1
    else: diff += 1; print('DIFF', name)
for t, env in [('pend', 'pendulum-v1'), ('mcc', 'mountaincar-continuous-v0')]:
    for s in range(1, 6):
        e, c = f'{E}/experts/{env}-s{s}', f'{R}/side-by-side/{t}-gairl-s{s}'
        for k in ['eval', 'eval_mean_action']:
            check(f'{t} expert s{s} {k}', j(f'{e}/summary.json').get(k), j(f'{c}/summary.json').get(k))
        check(f'{t} expert s{s} log.csv', log(f'{e}/log.csv'), log(f'{c}/log.csv'))
        for a in ['bc', 'gairl', 'mixgan', 'optiongan']:
            d, c = f'{E}/continuous/{t}-{a}-s{s}', f'{R}/continuous/runs/{t}-{a}-s{s}'
            sd, sc = j(f'{d}/summary.json'), j(f'{c}/summary.json')
            if a == 'bc':  # gairl bc's summary names its mean-action evaluation `eval`
                check(f'{t} bc s{s} mean action', sd['eval_greedy'], sc['eval'])
                check(f'{t} bc s{s} train_mse', sd['train_mse'], sc['train_mse'])
            else:
                for k in ['eval', 'eval_mean_action']:
                    check(f'{t} {a} s{s} {k}', sd.get(k), sc.get(k))
                check(f'{t} {a} s{s} log.csv', log(f'{d}/log.csv'), log(f'{c}/log.csv'))
print(f'{same} equal, {diff} different')
sys.exit(1 if diff else 0)
