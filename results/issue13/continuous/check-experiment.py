#!/usr/bin/env python3
"""Compares `gairl experiment continuous`'s Pendulum-v1 seed-1 runs with the committed CLI
runs (runs/pend-*-s1) and the side-by-side expert: configs, evaluations, demonstrations'
content, chosen demonstrations and every log.csv column but the wall time.
Usage (from the repository root; EXP is the experiment's --out):
  gairl experiment continuous --seeds 1 --experts-only --out EXP
  for r in pend-bc-s1 pend-gairl-s1 pend-mixgan-s1 pend-optiongan-s1; do
    gairl experiment continuous --seeds 1 --run $r --out EXP; done
  python3 results/issue13/continuous/check-experiment.py EXP"""
import csv, json, sys, tomllib
R='results/issue13'
E=sys.argv[1]
def j(p): return json.load(open(p))
def t(p): return tomllib.load(open(p,'rb'))
def logcsv(p, drop=('wall_time_s',)):
    rows=list(csv.DictReader(open(p)))
    return [{k:v for k,v in r.items() if k not in drop} for r in rows]
ok=True
def check(name, a, b):
    global ok
    same = a==b
    ok &= same
    print(f"{'EQUAL' if same else 'DIFF '} {name}")
# expert
ec, cc = t(f'{E}/experts/pendulum-v1-s1/config.toml'), t(f'{R}/side-by-side/pend-gairl-s1/config.toml')
check('expert config.toml', ec, cc)
es, cs = j(f'{E}/experts/pendulum-v1-s1/summary.json'), j(f'{R}/side-by-side/pend-gairl-s1/summary.json')
for k in ['eval','eval_mean_action','iterations','kept_iteration']:
    check(f'expert summary.{k}', es.get(k), cs.get(k))
print('  expert summary keys not compared:', sorted((set(es) | set(cs)) - {'eval','eval_mean_action','iterations','kept_iteration'}))
check('expert log.csv (all columns but wall_time_s)', logcsv(f'{E}/experts/pendulum-v1-s1/log.csv'), logcsv(f'{R}/side-by-side/pend-gairl-s1/log.csv'))
# demos: the CLI's content fingerprint is in the committed run's config.toml comment
first = open(f'{R}/continuous/runs/pend-gairl-s1/config.toml').readline()
print('  CLI demos:', first.strip()[:110])
for a in ['gairl','mixgan','optiongan']:
    d=f'{E}/continuous/pend-{a}-s1'; c=f'{R}/continuous/runs/pend-{a}-s1'
    check(f'{a} config.toml (parsed)', t(f'{d}/config.toml'), t(f'{c}/config.toml'))
    ourfirst=open(f'{d}/config.toml').readline()
    check(f'{a} demos fingerprint in config.toml comment', ourfirst.split('content ')[1].split(',')[0], first.split('content ')[1].split(',')[0])
    s, cs = j(f'{d}/summary.json'), j(f'{c}/summary.json')
    for k in ['eval','eval_mean_action','demo_indices','iterations']:
        check(f'{a} summary.{k}', s.get(k), cs.get(k))
    check(f'{a} log.csv (all columns but wall_time_s)', logcsv(f'{d}/log.csv'), logcsv(f'{c}/log.csv'))
    print(f'  {a}: eval {s["eval"]["mean"]:.2f}, mean action {s["eval_mean_action"]["mean"]:.2f}')
b = j(f'{E}/continuous/pend-bc-s1/summary.json'); cb = j(f'{R}/continuous/runs/pend-bc-s1/summary.json')
check('bc mean-action eval (experiment eval_greedy vs CLI eval)', b['eval_greedy'], cb['eval'])
check('bc train_mse', b.get('train_mse'), cb.get('train_mse'))
check('bc config (experiment BcJob.bc vs CLI config.toml)', t(f'{E}/continuous/pend-bc-s1/config.toml')['bc'], t(f'{R}/continuous/runs/pend-bc-s1/config.toml'))
print('ALL EQUAL' if ok else 'SOME DIFFER')
sys.exit(0 if ok else 1)
