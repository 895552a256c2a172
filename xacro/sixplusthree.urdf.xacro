<?xml version="1.0"?>
<!-- The opened tree of the 3-[R(RR-RRR)SR] robot. Parameters come from a YAML parameter set
     (SI units) passed as params:=FILE. Loops are cut at the three spherical joints S_i and at
     the revolute joint between links i3 (extension i7) and i5 of each five-bar; the cuts are
     listed in the closure sidecar written beside the URDF. -->
<robot name="sixplusthree" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="params" default=""/>
  <!-- legs: the per-leg frames and lengths of a set with per_leg corrections, derived by
       sixplusthree.description.urdf (absent: every leg is the nominal one turned by phi_i) -->
  <xacro:arg name="legs" default=""/>
  <xacro:property name="P" value="${xacro.load_yaml('$(arg params)')}"/>
  <xacro:property name="X" value="${xacro.load_yaml('$(arg legs)') if '$(arg legs)' else None}"/>
  <xacro:property name="G" value="${P['geometry']}"/>
  <xacro:property name="M" value="${P['motor']}"/>
  <xacro:property name="I" value="${P['inertia']}"/>
  <xacro:property name="L" value="${P['limits']}"/>
  <xacro:property name="rad" value="${L['link_radius']}"/>
  <xacro:property name="sigma" value="${1.0 if G['alpha_reading'] == 'outward' else -1.0}"/>

  <xacro:include filename="parts.xacro"/>
  <xacro:include filename="leg.xacro"/>
  <xacro:include filename="platform.xacro"/>

  <link name="base_link"/>
  <xacro:footprint/>
  <xacro:leg index="1" phi="0.0"/>
  <xacro:leg index="2" phi="${2.0 * pi / 3.0}"/>
  <xacro:leg index="3" phi="${4.0 * pi / 3.0}"/>
  <xacro:platform/>
  <xacro:if value="${P['gripper'] is not None}">
    <xacro:include filename="gripper.xacro"/>
    <xacro:gripper/>
  </xacro:if>
</robot>
