#!/bin/bash
B=/tmp/h12-new-gairl
for s in 2 3; do nice $B expert --env acrobot-v1 --seed $s --iterations 200 --eval-episodes 100 --threads 2 --out s$s-200 > s$s-200.log 2>&1; done
nice $B demos --model s1-200/policy.gairl --episodes 20 --seed 1 --threads 2 --out demos20.json > demos.log 2>&1
for a in gairl mixgan optiongan; do nice $B train --env acrobot-v1 --algo $a --demos demos20.json --n-demos 20 --seed 1 --iterations 100 --batch-steps 5000 --threads 2 --out irl-$a-s1 > irl-$a-s1.log 2>&1; done
