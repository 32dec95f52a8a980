import json, os, statistics as st, csv
import sys; R=sys.argv[1]
cd={}
for v,m,s,r in csv.reader(open('results/transfer/unchanged-policies.csv')): cd[(v,m,int(s))]=float(r)
def fmt(xs):
    if not xs: return 'pending'
    m=sum(xs)/len(xs); sd=st.pstdev(xs) if len(xs)>1 else 0.0
    return f"{m:.1f} ± {sd:.1f} ({', '.join(f'{x:.1f}' for x in xs)})" + ("" if len(xs)==5 else f" [{len(xs)} seeds]")
print("| Variant | (a) TRPO, true reward | (b) GAIRL reward | (b) MixGan reward | (b) OptionGan reward | (c) GAIRL policy | (c) MixGan policy | (c) OptionGan policy | (d) BC policy |")
print("|---|---|---|---|---|---|---|---|---|")
orig=[]
for m in ['gairl','mixgan','optiongan','bc']:
    xs=[json.load(open(f'{R}/cartpole-{m}-s{s}/summary.json'))['eval' if m!='bc' else 'eval_greedy']['mean'] for s in range(1,6)]
    orig.append(fmt(xs))
print(f"| cartpole-v0 (original) | | | | | {orig[0]} | {orig[1]} | {orig[2]} | {orig[3]} |")
for v in ['long-pole','heavy-cart']:
    row=[]
    for k in ['trpo','gairl-reward','mixgan-reward','optiongan-reward']:
        xs=[]
        for s in range(1,6):
            p=f'{R}/cartpole-v0.{v}/{k}-s{s}/summary.json'
            if os.path.exists(p): xs.append(json.load(open(p))['eval']['mean'])
        row.append(fmt(xs))
    for m in ['gairl','mixgan','optiongan','bc']:
        row.append(fmt([cd[(v,m,s)] for s in range(1,6)]))
    print(f"| cartpole-v0.{v} | "+" | ".join(row)+" |")

# Per-seed (a) and (b) values, written next to the table.
with open('results/transfer/trained-runs.csv', 'w') as f:
    f.write('variant,run,seed,mean,std,episodes\n')
    for v in ['long-pole', 'heavy-cart']:
        for k in ['trpo', 'gairl-reward', 'mixgan-reward', 'optiongan-reward']:
            for s in range(1, 6):
                p = f'{R}/cartpole-v0.{v}/{k}-s{s}/summary.json'
                if os.path.exists(p):
                    e = json.load(open(p))['eval']
                    f.write(f"{v},{k},{s},{e['mean']},{e['std']},{len(e['returns'])}\n")
