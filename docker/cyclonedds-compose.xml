<!-- Cyclone DDS inside the compose network (docker/compose.yaml, profile "exercise"): no multicast
     (bridge networks do not reliably carry it); every container of the exercise is a unicast peer,
     by its compose service name. -->
<CycloneDDS><Domain id="any">
  <General>
    <Interfaces><NetworkInterface autodetermine="true"/></Interfaces>
    <AllowMulticast>false</AllowMulticast>
  </General>
  <Discovery>
    <ParticipantIndex>auto</ParticipantIndex>
    <Peers>
      <Peer address="ship1"/>
      <Peer address="ship2"/>
      <Peer address="console"/>
    </Peers>
  </Discovery>
</Domain></CycloneDDS>
