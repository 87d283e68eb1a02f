# Fits the curves of this folder: c sinh(σt) as the case does, and A e^(σt) + B e^(−σt) from 0.03 s and from 0.1 s (python3 fit.py FILE…).
import sys, numpy as np
k=np.pi/0.1
def fit(t,a,shape):
    best=None
    for s in np.linspace(0.05,40,8000):
        if shape=='sinh':
            F=np.sinh(s*t)[:,None]
        else:
            F=np.stack([np.exp(s*(t-t[0])),np.exp(-s*(t-t[0]))],1)
        c,res,*_=np.linalg.lstsq(F,a,rcond=None)
        r=((F@c-a)**2).sum()
        if best is None or r<best[0]: best=(r,s,c)
    return best[1]
for f in sys.argv[1:]:
    d=np.loadtxt(f)
    t,a=d[:,0],d[:,1]
    end=np.argmax(np.abs(a)>=0.1/k) if (np.abs(a)>=0.1/k).any() else len(a)
    m=(t>=0.03)&(np.arange(len(t))<=end)
    m2=(t>=0.1)&(np.arange(len(t))<=end)
    print(f.split('/')[-1], "sinh %.2f"%fit(t[m],a[m],'sinh'), "free %.2f"%fit(t[m],a[m],'free'), "free>0.1 %.2f"%fit(t[m2],a[m2],'free'), "end %.3f"%t[min(end,len(t)-1)])
