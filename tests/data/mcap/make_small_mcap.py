"""Writes small-{stored,lz4,zstd}.mcap: a ROS 2 bag file in MCAP built from the public
specification (mcap.dev/spec) without efio, its chunk compressed by the lz4 and zstd
command-line tools: 4 IMU samples (gyro 0.01 0.02 0.03, acc 0 0 9.81 at 1.000-1.003 s)
and 4 dvs_msgs/msg/EventArray of 3 events each. Run in this folder: python3 make_small_mcap.py"""
import struct, subprocess
def rec(op, content): return bytes([op])+struct.pack('<Q',len(content))+content
def s(t): b=t.encode(); return struct.pack('<I',len(b))+b
class Cdr:
    def __init__(self): self.b=bytearray(b'\x00\x01\x00\x00')
    def al(self,n):
        while (len(self.b)-4)%n: self.b.append(0)
    def p(self,fmt,*v):
        n=struct.calcsize('<'+fmt); self.al(min(n,8)); self.b+=struct.pack('<'+fmt,*v)
    def string(self,t): self.p('I',len(t)+1); self.b+=t.encode()+b'\0'
def imu(t):
    c=Cdr(); c.p('i',t//10**9); c.p('I',t%10**9); c.string('imu')
    for v in (0,0,0,1): c.p('d',v)
    for i in range(9): c.p('d',0)
    for v in (0.01,0.02,0.03): c.p('d',v)
    for i in range(9): c.p('d',0)
    for v in (0,0,9.81): c.p('d',v)
    for i in range(9): c.p('d',0)
    return bytes(c.b)
def events(t):
    c=Cdr(); c.p('i',t//10**9); c.p('I',t%10**9); c.string('dvs'); c.p('I',180); c.p('I',240); c.p('I',3)
    for k,(x,y,pol) in enumerate(((3,4,1),(200,100,0),(239,179,1))):
        tt=t-1000*(3-k); c.p('H',x); c.p('H',y); c.p('i',tt//10**9); c.p('I',tt%10**9); c.p('B',pol)
    return bytes(c.b)
schema1=struct.pack('<H',1)+s('sensor_msgs/msg/Imu')+s('ros2msg')+s('Header header')
schema2=struct.pack('<H',2)+s('dvs_msgs/msg/EventArray')+s('ros2msg')+s('Header header')
ch1=struct.pack('<HH',1,1)+s('/dvs/imu')+s('cdr')+struct.pack('<I',0)
ch2=struct.pack('<HH',2,2)+s('/dvs/events')+s('cdr')+struct.pack('<I',0)
inner=b''
seq=0
for k in range(4):
    t=10**9+k*10**6
    for ch,data in ((2,events(t)),(1,imu(t))):
        inner+=rec(5, struct.pack('<HIQQ',ch,seq,t,t)+data); seq+=1
open('inner.bin', 'wb').write(inner)
subprocess.run(['lz4','-q','-f','inner.bin','inner.lz4'],check=True)
subprocess.run(['zstd','-q','-f','inner.bin','-o','inner.zstd'],check=True)
for comp in ('','lz4','zstd'):
    packed=inner if comp=='' else open('inner.'+comp,'rb').read()
    chunk=struct.pack('<QQQI',10**9,10**9+3*10**6,len(inner),0)+s(comp)+struct.pack('<Q',len(packed))+packed
    out=b'\x89MCAP0\r\n'+rec(1,s('ros2')+s('efio'))+rec(3,schema1)+rec(4,ch1)+rec(3,schema2)+rec(4,ch2)+rec(6,chunk)+rec(15,struct.pack('<I',0))
    summary=len(out)
    out+=rec(3,schema1)+rec(4,ch1)+rec(3,schema2)+rec(4,ch2)
    out+=rec(2,struct.pack('<QQI',summary,0,0))+b'\x89MCAP0\r\n'
    open('small-%s.mcap'%(comp or 'stored'),'wb').write(out)
import os
for f in ('inner.bin', 'inner.lz4', 'inner.zstd'):
    os.remove(f)
