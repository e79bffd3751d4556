#!/usr/bin/env python3
# Why Winograd stays fp32: the error of F(4x4, 3x3) with bf16 transformed operands (V and U rounded
# to bf16, exact accumulation, as a vdpbf16ps GEMM would do it) against the bf16 direct convolution
# (inputs and weights rounded to bf16), on one 4x4 output tile, post-ReLU inputs and Kaiming weights,
# as the largest error over the largest output; median of 20 draws per channel count.
#   /usr/bin/python3 bench/winograd_bf16_error.py    (numpy only; prints one line per Cin)
import numpy as np

BT=np.array([[4,0,-5,0,1,0],[0,-4,-4,1,1,0],[0,4,-4,-1,1,0],[0,-2,-1,2,1,0],[0,2,-1,-2,1,0],[0,4,0,-5,0,1]],dtype=np.float64)
G=np.array([[1/4,0,0],[-1/6,-1/6,-1/6],[-1/6,1/6,-1/6],[1/24,1/12,1/6],[1/24,-1/12,1/6],[0,0,1]])
AT=np.array([[1,1,1,1,1,0],[0,1,-1,2,-2,0],[0,1,1,4,4,0],[0,1,-1,8,-8,1]],dtype=np.float64)
def bf16(x):
  x=np.asarray(x,dtype=np.float32); u=x.view(np.uint32).astype(np.uint64)
  r=((u+0x7fff+((u>>16)&1))>>16)<<16
  return r.astype(np.uint32).view(np.float32).astype(np.float64)
rng=np.random.default_rng(0)
for cin in (64,256):
  errs_w=[];errs_d=[]
  for trial in range(20):
    d=np.maximum(rng.standard_normal((cin,6,6)),0)  # post-ReLU-ish activations
    g=rng.standard_normal((cin,3,3))*np.sqrt(2/(9*cin))
    ref=np.array([[(d[:,y:y+3,x:x+3]*g).sum() for x in range(4)] for y in range(4)])
    mag=np.abs(ref).max()
    # bf16 direct: round d and g to bf16, exact accumulate
    db,gb=bf16(d),bf16(g)
    dirr=np.array([[(db[:,y:y+3,x:x+3]*gb).sum() for x in range(4)] for y in range(4)])
    U=bf16(np.einsum('ij,cjk,lk->cil',G,g,G)); V=bf16(np.einsum('ij,cjk,lk->cil',BT,d,BT))
    M=(U*V).sum(0); Y=AT@M@AT.T
    errs_w.append(np.abs(Y-ref).max()/mag); errs_d.append(np.abs(dirr-ref).max()/mag)
  print(cin, "bf16 direct rel err %.2e"%np.median(errs_d), "bf16 winograd rel err %.2e"%np.median(errs_w))
