<?xml version="1.0" encoding="UTF-8"?>
<!-- A spacecraft rendezvous in the manner of the ARCH benchmark, written for
     hybrid-robot with numbers of its own (the same model as
     hybrid_analysis::reach::benchmarks::rendezvous): the chaser's position
     (x, y) and velocity (vx, vy) relative to the target, and a clock t; a
     gentle controller while x <= -100 (approach), a firmer one beyond
     (attempt), free drift in the linearised orbit (passive) once the mission
     is aborted at t = 120. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="rendezvous">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="vx" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="vy" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="close" type="label" local="false" />
    <param name="abort_approach" type="label" local="false" />
    <param name="abort_attempt" type="label" local="false" />
    <location id="1" name="approach">
      <invariant>x &lt;= -100 &amp; t &lt;= 120</invariant>
      <flow>x' == vx &amp; y' == vy &amp; vx' == -0.01*x - 0.2*vx + 0.008*vy &amp; vy' == -0.01*y - 0.008*vx - 0.2*vy &amp; t' == 1</flow>
    </location>
    <location id="2" name="attempt">
      <invariant>x &gt;= -100 &amp; t &lt;= 120</invariant>
      <flow>x' == vx &amp; y' == vy &amp; vx' == -0.04*x - 0.4*vx + 0.008*vy &amp; vy' == -0.04*y - 0.008*vx - 0.4*vy &amp; t' == 1</flow>
    </location>
    <location id="3" name="passive">
      <invariant>t &gt;= 120</invariant>
      <flow>x' == vx &amp; y' == vy &amp; vx' == 0.000048*x + 0.008*vy &amp; vy' == -0.008*vx &amp; t' == 1</flow>
    </location>
    <transition source="1" target="2">
      <label>close</label>
      <guard>x &gt;= -100</guard>
    </transition>
    <transition source="1" target="3">
      <label>abort_approach</label>
      <guard>t &gt;= 120</guard>
    </transition>
    <transition source="2" target="3">
      <label>abort_attempt</label>
      <guard>t &gt;= 120</guard>
    </transition>
  </component>
</sspaceex>
