<?xml version="1.0" encoding="UTF-8"?>
<!-- A clock that moves from `before` to `after` at t = 120: in `after`,
     t >= 120 holds at every state, so a forbidden `t < 120` there is met
     by the closure of the reach sets only (at t = 120), never by a run.
     Written for hybrid-robot's reach tests. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="sys">
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="before">
      <invariant>t &lt;= 120</invariant>
      <flow>t' == 1</flow>
    </location>
    <location id="2" name="after">
      <invariant>t &gt;= 120</invariant>
      <flow>t' == 1</flow>
    </location>
    <transition source="1" target="2">
      <guard>t &gt;= 120</guard>
    </transition>
  </component>
</sspaceex>
