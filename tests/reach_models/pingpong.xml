<?xml version="1.0" encoding="UTF-8"?>
<!-- Two locations that may hand over to each other at any x in the
     overlap [0.5, 1] going right and [0, 0.5] going left: the entry sets
     repeat, so the jump tree closes once a new entry set is inside one
     already explored. Written for hybrid-robot's reach tests. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="sys">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="right">
      <invariant>x &lt;= 1</invariant>
      <flow>x' == 1</flow>
    </location>
    <location id="2" name="left">
      <invariant>x &gt;= 0</invariant>
      <flow>x' == -1</flow>
    </location>
    <transition source="1" target="2">
      <guard>x &gt;= 0.5</guard>
    </transition>
    <transition source="2" target="1">
      <guard>x &lt;= 0.5</guard>
    </transition>
  </component>
</sspaceex>
