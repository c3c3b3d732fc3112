<?xml version="1.0" encoding="iso-8859-1"?>
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="tank">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="u" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="false"/>
    <param name="c" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="y" type="real" local="true" d1="1" d2="1" dynamics="any"/>
    <location id="1" name="fill" x="100" y="80" width="120" height="60">
      <invariant>x &lt;= 10 &amp; u &gt;= 0 &amp; u &lt;= 1</invariant>
      <flow>x' == -c*x + u &amp; y' == 1 &amp; c' == 0</flow>
      <note>u has no flow here: a free input in [0, 1]</note>
    </location>
    <location id="2" name="drain" x="300" y="80">
      <invariant></invariant>
      <flow>x' == -x &amp; y' == 1 &amp; u' == 0</flow>
    </location>
    <transition source="1" target="2">
      <guard>x &gt;= 1.5</guard>
      <assignment>0 &lt;= y' &lt;= 0.5</assignment>
      <labelposition x="1" y="2" width="10" height="10"/>
      <middlepoint x="3" y="4"/>
      <waypoints><waypoint x="1" y="1"/><waypoint x="2" y="2"/></waypoints>
    </transition>
  </component>
  <component id="sys">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="u" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <bind component="tank" as="tank1" x="10" y="10">
      <map key="x">x</map>
      <map key="u">u</map>
      <map key="c">0.5</map>
      <note>c is fixed by the bind</note>
    </bind>
  </component>
</sspaceex>
