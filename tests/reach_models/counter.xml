<?xml version="1.0" encoding="UTF-8"?>
<!-- A deterministic counter: every time unit the clock x is reset and c
     counts one more jump, so c = k after k jumps, at t = k.
     Written for hybrid-robot's reach tests. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="sys">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="c" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="count">
      <invariant>x &lt;= 1</invariant>
      <flow>x' == 1 &amp; c' == 0</flow>
    </location>
    <transition source="1" target="1">
      <guard>x &gt;= 1</guard>
      <assignment>x := 0 &amp; c := c + 1</assignment>
    </transition>
  </component>
</sspaceex>
